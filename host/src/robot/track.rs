//! What the position readings of one move mean: a sans-IO state machine that the
//! [mission runner](super::mission) feeds with readings and the clock, and that answers with a
//! [`Verdict`] (on the way, at the target, confirmed, reset, stalled). It does no I/O, so every
//! rule here is tested on plain numbers.
//!
//! # Plausible readings
//! While driving from counts `P` to `T`, every reading lies, per wheel, between `P` and `T`
//! (plus the slack) and does not move away from `T`. It is a *good* reading (one a re-base may
//! start from) if, besides, both wheels have come about equally far: the motion compiler's moves
//! are rotations in place and straights, both wheels run the same profile over nearly the same
//! distance, so a reading with a corrupted digit in one count (the protocol has no checksum)
//! shows as lopsided progress.
//!
//! # Phases
//! [`Phase::OnTheWay`] until a reading lies within the tolerance of the target, then
//! [`Phase::Arriving`] until `E` reads `(0, 0)` (or the settle timeout passes: speed noise at
//! rest), then [`Phase::Still`]: one more reading at the target confirms the move (so a single
//! corrupted reading cannot). A reading off the target sends it back on the way. Two implausible
//! readings in a row are a [`Verdict::Reset`].
//!
//! # Stalls
//! Progress is the distance still to go (the larger of the two wheels'). A move whose counters
//! have come no closer to the target for the stall timeout, away from the target, is a
//! [`Verdict::Stalled`]: the motors are commanded and the wheels do not turn (an obstacle, a
//! blocked wheel). Measuring the distance to go rather than any change of the counters makes a
//! wheel that jitters by a pulse against a wall stall all the same.

use std::time::Duration;

/// Is `v` within `[min(a, b) - slack, max(a, b) + slack]`?
pub fn within(v: i32, a: i32, b: i32, slack: i32) -> bool {
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    i64::from(v) >= i64::from(lo) - i64::from(slack)
        && i64::from(v) <= i64::from(hi) + i64::from(slack)
}

/// `|a - b|` without overflow.
pub fn dist(a: i32, b: i32) -> i64 {
    (i64::from(a) - i64::from(b)).abs()
}

/// Both counters within `tol` pulses of `target`?
pub fn at(read: (i32, i32), target: (i32, i32), tol: i32) -> bool {
    let tol = i64::from(tol.max(0));
    dist(read.0, target.0) <= tol && dist(read.1, target.1) <= tol
}

/// Have both wheels come equally far from `from` towards `to` (within the difference of their
/// distances plus `slack`)? True of every reading of a rotation in place or a straight; a
/// corrupted digit in one count breaks it unless the error is within `slack`.
pub fn even_progress(read: (i32, i32), from: (i32, i32), to: (i32, i32), slack: i32) -> bool {
    let (d0, d1) = (dist(to.0, from.0), dist(to.1, from.1));
    let (p0, p1) = (dist(read.0, from.0), dist(read.1, from.1));
    (p0 - p1).abs() <= (d0 - d1).abs() + i64::from(slack)
}

/// Is `read` a plausible reading while driving from `from` to `to`, after `last`?
pub fn plausible(
    read: (i32, i32),
    from: (i32, i32),
    to: (i32, i32),
    last: (i32, i32),
    slack: i32,
) -> bool {
    let s = i64::from(slack);
    within(read.0, from.0, to.0, slack)
        && within(read.1, from.1, to.1, slack)
        && dist(read.0, to.0) <= dist(last.0, to.0) + s
        && dist(read.1, to.1) <= dist(last.1, to.1) + s
}

/// How many moves past the journal's last confirmed one a resumed mission looks for the robot.
/// The journal syncs each entry before the next move is sent, so a crash loses at most the entry
/// being written; a power loss may take the last synced one with it (the tests cut anywhere in
/// the last two lines); and the robot may be driving the move after them, sent before the crash.
pub const RESUME_LOOKAHEAD: usize = 3;

/// Where a resumed mission finds the robot, from its counters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Found {
    /// At the end of move `index` (its targets, within the tolerance); `None`: at the start.
    AtEnd(Option<usize>),
    /// On the way to the targets of move `index`: it was interrupted, and is driven on from
    /// where the robot is (its targets are absolute).
    InMove(usize),
    /// Nowhere along the next moves: the counters were reset.
    Reset,
}

/// Where counters `read` put the robot, given that the moves before `next` are confirmed (the
/// last at `counts`): on the way of move `next` or one of the [`RESUME_LOOKAHEAD`] - 1 after it
/// (each taken from the previous one's targets), the first whose way holds `read` within the
/// tolerance; failing that, within the slack. Looking within the tolerance first settles the
/// junction of two moves: a robot a few pulses into a move lies within the slack of the end of
/// the one before it too, and must not be sent back there while it drives on.
pub fn locate(
    targets: &[(i32, i32)],
    next: usize,
    counts: (i32, i32),
    read: (i32, i32),
    rules: &TrackRules,
) -> Found {
    let last = next.checked_sub(1);
    if next >= targets.len() {
        let slack = rules.slack;
        return if dist(read.0, counts.0) <= i64::from(slack)
            && dist(read.1, counts.1) <= i64::from(slack)
        {
            Found::AtEnd(last)
        } else {
            Found::Reset
        };
    }
    for margin in [rules.tolerance.max(0), rules.slack] {
        let mut from = counts;
        for (j, &to) in targets.iter().enumerate().skip(next).take(RESUME_LOOKAHEAD) {
            if plausible(read, from, to, from, margin) {
                return if at(read, to, rules.tolerance) {
                    Found::AtEnd(Some(j))
                } else if at(read, from, rules.tolerance) {
                    Found::AtEnd(j.checked_sub(1))
                } else {
                    Found::InMove(j)
                };
            }
            from = to;
        }
    }
    Found::Reset
}

/// Does `read` look like counters that restarted from zero (a reset): nearer to `(0, 0)` than to
/// `last_good`, where the robot was last seen? A reset robot's counters have counted from zero
/// since; a robot that is merely further on than the runner thought (or was moved by someone
/// else) reads near its old counters, and re-basing it by them would shift the mission.
pub fn looks_reset(read: (i32, i32), last_good: (i32, i32)) -> bool {
    let norm = |a: i64, b: i64| a.abs().max(b.abs());
    norm(i64::from(read.0), i64::from(read.1))
        < norm(dist(read.0, last_good.0), dist(read.1, last_good.1))
}

/// The rules a [`MoveTrack`] applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrackRules {
    /// A move is reached when both counters are within this many pulses of their targets.
    pub tolerance: i32,
    /// Pulses a reading may lie outside the move's range (or fall back) before it is suspect.
    pub slack: i32,
    /// No progress towards the target for this long (while not at it): stalled.
    pub stall_timeout: Duration,
    /// Counters at the target whose `E` never reads `(0, 0)` count as still after this long.
    pub settle_timeout: Duration,
}

/// Where a move stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Driving; `suspect` is the last reading if it was implausible (a second in a row means a
    /// reset).
    OnTheWay {
        /// The previous reading, when it was implausible.
        suspect: Option<(i32, i32)>,
    },
    /// At the target since `since`, the wheels not yet seen standing still.
    Arriving {
        /// When the counters first read at the target.
        since: Duration,
    },
    /// At the target and the wheels stand still: the next reading at the target confirms.
    Still,
}

/// What a reading means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// On the way (or one implausible reading, not yet a reset): poll again after the interval.
    OnTheWay,
    /// At the target, the wheels not yet known to stand still: read the speeds
    /// ([`MoveTrack::on_speeds`]).
    CheckSpeeds,
    /// At the target, the wheels standing still: poll once more, at once.
    Still,
    /// Reached: the move is confirmed.
    Confirmed,
    /// Two implausible readings in a row: `prev` then `read`. The robot was reset (identical
    /// readings: its wheels stand still; different: it drives in its zeroed frame).
    Reset {
        /// The first implausible reading.
        prev: (i32, i32),
        /// The second.
        read: (i32, i32),
    },
    /// No progress towards the target for the stall timeout, away from it.
    Stalled {
        /// The reading.
        read: (i32, i32),
    },
}

/// One move's readings so far.
#[derive(Clone, Debug)]
pub struct MoveTrack {
    rules: TrackRules,
    target: (i32, i32),
    /// Counters the move started from (or was re-based to).
    from: (i32, i32),
    /// The last plausible reading with even progress: where a re-base starts from.
    last_good: (i32, i32),
    /// When the poll that read `last_good` was sent: the robot stood there then or later.
    last_good_asked: Duration,
    /// When the first of the implausible readings that make a reset arrived: the reset came
    /// before it.
    suspect_at: Duration,
    phase: Phase,
    /// The smallest distance still to go so far (from the move's start; `None` after a re-base
    /// or a false alarm, until the next reading), and when it was last reduced.
    best_to_go: Option<i64>,
    last_progress: Duration,
}

/// The larger of the two wheels' distances from `read` to `target`, pulses.
pub fn to_go(read: (i32, i32), target: (i32, i32)) -> i64 {
    dist(read.0, target.0).max(dist(read.1, target.1))
}

impl MoveTrack {
    /// A move from counters `from` to `target`, its command sent at `now`.
    pub fn new(rules: TrackRules, from: (i32, i32), target: (i32, i32), now: Duration) -> Self {
        Self {
            rules,
            target,
            from,
            last_good: from,
            last_good_asked: now,
            suspect_at: now,
            phase: Phase::OnTheWay { suspect: None },
            best_to_go: Some(to_go(from, target)),
            last_progress: now,
        }
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The last good reading (see the module docs).
    pub fn last_good(&self) -> (i32, i32) {
        self.last_good
    }

    /// The counters the move started from (or was last re-based to).
    pub fn from(&self) -> (i32, i32) {
        self.from
    }

    /// Is `read` plausible for this move now?
    pub fn is_plausible(&self, read: (i32, i32)) -> bool {
        plausible(read, self.from, self.target, self.last_good, self.rules.slack)
    }

    /// The last reading, if it was implausible: the next one tells a reset from a corrupted
    /// reply.
    pub fn suspect(&self) -> Option<(i32, i32)> {
        match self.phase {
            Phase::OnTheWay { suspect } => suspect,
            _ => None,
        }
    }

    /// The last good reading's poll was sent at this time or later (see
    /// [`MoveTrack::on_reading_asked`]).
    pub fn last_good_asked(&self) -> Duration {
        self.last_good_asked
    }

    /// How long the robot was out of sight before the reset a [`Verdict::Reset`] reports: from
    /// the poll of the last good reading to the arrival of the first implausible one. Whatever
    /// it drove in that time before the reset, its zeroed counters do not show.
    pub fn unseen(&self) -> Duration {
        self.suspect_at.saturating_sub(self.last_good_asked)
    }

    /// A position reading that arrived at `now`.
    pub fn on_reading(&mut self, read: (i32, i32), now: Duration) -> Verdict {
        self.on_reading_asked(read, now, now)
    }

    /// A position reading asked for at `asked` that arrived at `now`.
    pub fn on_reading_asked(
        &mut self,
        read: (i32, i32),
        asked: Duration,
        now: Duration,
    ) -> Verdict {
        let ok = self.is_plausible(read);
        if ok {
            // a re-base starts from the last reading that is also even (a lopsided one may
            // carry a corrupted digit, and a reset right after it would make it stick)
            if even_progress(read, self.from, self.target, self.rules.slack) {
                self.last_good = read;
                self.last_good_asked = asked;
            }
        }
        if at(read, self.target, self.rules.tolerance) {
            // Reached only once the wheels stand still: a move started while the last one
            // still turns a wheel inherits its speed difference, which the profile then
            // carries through the whole acceleration (a heading error of degrees).
            return match self.phase {
                Phase::Still => Verdict::Confirmed,
                Phase::Arriving { .. } => Verdict::CheckSpeeds,
                Phase::OnTheWay { .. } => {
                    self.phase = Phase::Arriving { since: now };
                    Verdict::CheckSpeeds
                }
            };
        }
        let suspect = match self.phase {
            Phase::OnTheWay { suspect } if !ok => suspect,
            _ => None,
        };
        self.phase = Phase::OnTheWay { suspect: None };
        let left = to_go(read, self.target);
        // (progress only from plausible readings: a corrupted one near the target is none)
        if ok && self.best_to_go.is_none_or(|best| left < best) {
            self.best_to_go = Some(left);
            self.last_progress = now;
        }
        if !ok {
            if let Some(prev) = suspect {
                return Verdict::Reset { prev, read };
            }
            self.phase = Phase::OnTheWay { suspect: Some(read) };
            self.suspect_at = now;
            // A suspect reading decides nothing on its own: the next one tells a reset from a
            // corrupted reply. Judged a stall, a reset after lost replies (each a reply timeout
            // without news) would be reported as an obstacle and never re-based.
            return Verdict::OnTheWay;
        }
        if now.saturating_sub(self.last_progress) >= self.rules.stall_timeout {
            return Verdict::Stalled { read };
        }
        Verdict::OnTheWay
    }

    /// The wheel speeds (`E`) read at `now`, after [`Verdict::CheckSpeeds`]; returns whether the
    /// wheels count as standing still.
    pub fn on_speeds(&mut self, speeds: (i32, i32), now: Duration) -> bool {
        let since = match self.phase {
            Phase::Arriving { since } => since,
            Phase::Still => return true,
            Phase::OnTheWay { .. } => return false,
        };
        if speeds == (0, 0) || now.saturating_sub(since) >= self.rules.settle_timeout {
            self.phase = Phase::Still;
            true
        } else {
            false
        }
    }

    /// The two implausible readings were corrupted after all (the robot, stopped, read as on the
    /// way): forget them; the move is sent again at `now`.
    pub fn false_alarm(&mut self, now: Duration) {
        self.phase = Phase::OnTheWay { suspect: None };
        self.best_to_go = None;
        self.last_progress = now;
    }

    /// The counters were re-based to `counts` and the move sent again at `now`.
    pub fn rebased(&mut self, counts: (i32, i32), now: Duration) {
        self.from = counts;
        self.last_good = counts;
        self.last_good_asked = now;
        self.false_alarm(now);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RULES: TrackRules = TrackRules {
        tolerance: 3,
        slack: 50,
        stall_timeout: Duration::from_secs(3),
        settle_timeout: Duration::from_millis(300),
    };

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    #[test]
    fn a_move_is_confirmed_only_standing_still_at_the_target_twice() {
        let mut t = MoveTrack::new(RULES, (0, 0), (1000, 1000), ms(0));
        assert_eq!(t.on_reading((400, 400), ms(10)), Verdict::OnTheWay);
        assert_eq!(t.on_reading((999, 1001), ms(20)), Verdict::CheckSpeeds);
        assert!(!t.on_speeds((30, 30), ms(21)));
        assert_eq!(t.on_reading((1000, 1000), ms(30)), Verdict::CheckSpeeds);
        assert!(t.on_speeds((0, 0), ms(31)));
        assert_eq!(t.phase(), Phase::Still);
        // A reading off the target (an overshoot, a corrupted one) starts over.
        assert_eq!(t.on_reading((990, 1000), ms(40)), Verdict::OnTheWay);
        assert_eq!(t.on_reading((1000, 1000), ms(50)), Verdict::CheckSpeeds);
        assert!(t.on_speeds((5, 0), ms(400)), "settle timeout: speed noise at rest");
        assert_eq!(t.on_reading((1000, 1000), ms(410)), Verdict::Confirmed);
    }

    #[test]
    fn two_implausible_readings_in_a_row_are_a_reset() {
        let mut t = MoveTrack::new(RULES, (2000, 2000), (3000, 1000), ms(0));
        assert_eq!(t.on_reading((2400, 1600), ms(10)), Verdict::OnTheWay);
        assert_eq!(t.last_good(), (2400, 1600));
        // One implausible reading is only suspect.
        assert_eq!(t.on_reading((0, 0), ms(20)), Verdict::OnTheWay);
        assert_eq!(t.on_reading((2500, 1500), ms(30)), Verdict::OnTheWay);
        assert_eq!(t.on_reading((0, 0), ms(40)), Verdict::OnTheWay);
        assert_eq!(
            t.on_reading((30, -30), ms(50)),
            Verdict::Reset { prev: (0, 0), read: (30, -30) }
        );
        t.rebased((2530, 1470), ms(60));
        assert_eq!(t.from(), (2530, 1470));
        assert_eq!(t.on_reading((2600, 1400), ms(70)), Verdict::OnTheWay);
    }

    #[test]
    fn lopsided_readings_are_not_good() {
        let mut t = MoveTrack::new(RULES, (0, 0), (2000, 2000), ms(0));
        t.on_reading((500, 500), ms(10));
        // Plausible (within the range, not moving away) but 300 pulses lopsided.
        assert_eq!(t.on_reading((900, 600), ms(20)), Verdict::OnTheWay);
        assert_eq!(t.last_good(), (500, 500));
    }

    #[test]
    fn counters_that_come_no_closer_are_a_stall() {
        let mut t = MoveTrack::new(RULES, (0, 0), (2000, 2000), ms(0));
        assert_eq!(t.on_reading((700, 700), ms(100)), Verdict::OnTheWay);
        assert_eq!(t.on_reading((700, 700), ms(3099)), Verdict::OnTheWay);
        assert_eq!(t.on_reading((700, 700), ms(3100)), Verdict::Stalled { read: (700, 700) });
        // A wheel jittering by a pulse against a wall makes no progress either.
        let mut t = MoveTrack::new(RULES, (0, 0), (2000, 2000), ms(0));
        assert_eq!(t.on_reading((700, 700), ms(100)), Verdict::OnTheWay);
        for k in 1..30 {
            assert_eq!(
                t.on_reading((700 - k % 2, 700), ms(100 + 100 * k as u64)),
                Verdict::OnTheWay
            );
        }
        assert_eq!(t.on_reading((699, 700), ms(3100)), Verdict::Stalled { read: (699, 700) });
        // Progress, however slow, is not a stall.
        let mut t = MoveTrack::new(RULES, (0, 0), (2000, 2000), ms(0));
        for k in 0..100 {
            assert_eq!(t.on_reading((k, k), ms(2000 * k as u64)), Verdict::OnTheWay);
        }
        // Counted from the command: a robot that never starts stalls too.
        let mut t = MoveTrack::new(RULES, (0, 0), (2000, 2000), ms(0));
        assert_eq!(t.on_reading((0, 0), ms(3000)), Verdict::Stalled { read: (0, 0) });
    }

    #[test]
    fn a_suspect_reading_after_lost_replies_is_no_stall() {
        // Two replies lost after (700, 700) (a reply timeout each), then the robot reads zero: a
        // reset, told by the next reading, not a stall on the first.
        let mut t = MoveTrack::new(RULES, (0, 0), (2000, 2000), ms(0));
        assert_eq!(t.on_reading((700, 700), ms(100)), Verdict::OnTheWay);
        assert_eq!(t.on_reading((0, 0), ms(3200)), Verdict::OnTheWay);
        assert_eq!(t.on_reading((0, 0), ms(3210)), Verdict::Reset { prev: (0, 0), read: (0, 0) });
        // The robot was out of sight from the poll of (700, 700) to the first zero reading.
        assert_eq!(t.unseen(), ms(3200) - ms(100));
        // A corrupted reply instead: the next plausible reading decides, here a stall.
        let mut t = MoveTrack::new(RULES, (0, 0), (2000, 2000), ms(0));
        assert_eq!(t.on_reading((700, 700), ms(100)), Verdict::OnTheWay);
        assert_eq!(t.on_reading((2700, 700), ms(3200)), Verdict::OnTheWay);
        assert_eq!(t.on_reading((700, 700), ms(3210)), Verdict::Stalled { read: (700, 700) });
    }

    #[test]
    fn a_resumed_robot_is_found_along_the_next_moves() {
        let t = [(1000, 1000), (1500, 500), (3000, 2000), (3500, 1500), (5000, 3000)];
        let find = |next: usize, read| {
            let counts = if next == 0 { (0, 0) } else { t[next - 1] };
            locate(&t, next, counts, read, &RULES)
        };
        assert_eq!(find(0, (0, 0)), Found::AtEnd(None));
        assert_eq!(find(2, (1500, 500)), Found::AtEnd(Some(1)));
        assert_eq!(find(2, (2000, 1000)), Found::InMove(2));
        assert_eq!(find(2, (3001, 1998)), Found::AtEnd(Some(2)));
        // Two entries lost: the robot at the end of move 3, or driving move 4.
        assert_eq!(find(2, (3500, 1500)), Found::AtEnd(Some(3)));
        assert_eq!(find(2, (4200, 2200)), Found::InMove(4));
        // A few pulses into a move: that move, not the end of the one before (within its slack).
        assert_eq!(find(2, (3007, 1993)), Found::InMove(3));
        assert_eq!(find(2, (2999, 2001)), Found::AtEnd(Some(2)));
        // Beyond the look-ahead, or off every move's way: a reset.
        assert_eq!(find(1, (4200, 2200)), Found::Reset);
        assert_eq!(find(2, (0, 0)), Found::Reset);
        assert_eq!(find(5, (5000, 3001)), Found::AtEnd(Some(4)));
        assert_eq!(find(5, (0, 0)), Found::Reset);
    }

    #[test]
    fn only_counters_near_zero_look_reset() {
        assert!(looks_reset((0, 0), (800, 800)));
        assert!(looks_reset((30, -40), (170_000, 160_000)));
        // Further on than the move, near the old counters: not a reset.
        assert!(!looks_reset((170_889, 163_023), (171_300, 162_600)));
    }

    #[test]
    fn plausibility_rules() {
        assert!(within(5, 10, 0, 0) && within(-3, 0, 10, 3) && !within(-4, 0, 10, 3));
        assert!(plausible((50, 50), (0, 0), (100, 100), (40, 40), 5));
        assert!(!plausible((30, 30), (0, 0), (100, 100), (40, 40), 5), "moved away");
        assert!(!plausible((200, 50), (0, 0), (100, 100), (0, 0), 5), "beyond the target");
        assert!(even_progress((50, -50), (0, 0), (100, -100), 0));
        assert!(!even_progress((80, -20), (0, 0), (100, -100), 50));
        assert!(at((98, 102), (100, 100), 2) && !at((97, 100), (100, 100), 2));
    }
}
