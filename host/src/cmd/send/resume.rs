//! `--resume`: the journal that must exist, and what `--resume --dry-run` reads from it.

use khepera_protocol::text::Command;

use crate::robot::command_text;
use crate::robot::drive_constants::{self};
use crate::robot::journal::{self, JournalContents, JournalError};

use super::mission::{compile_plan, drive_config, Mission};
use super::{SendArgs, SendError};

/// What `--resume --dry-run` found in the journal (read only, never changed).
#[derive(Clone, Debug, PartialEq)]
pub struct ResumeView {
    /// The journal's contents, checked against the mission.
    pub contents: JournalContents,
    /// The first move a resumed run drives, if the robot stands at the end of the journal's last
    /// confirmed move (it is found from its counters: up to [`RESUME_LOOKAHEAD`] moves on).
    pub next: usize,
    /// The exact lines a resumed run writes before its first poll, when the robot is found at
    /// `next`: the sync line, `B`, `R` (where is it?), `J` (or nothing with `--direct`), then
    /// one position command per remaining move.
    pub lines: Vec<String>,
}

/// The journal of `args` read and checked against `mission` for `--resume --dry-run`.
pub fn resume_view(args: &SendArgs, mission: &Mission) -> Result<ResumeView, SendError> {
    let path = journal_to_resume(args)?;
    let contents = journal::read(path)?;
    if let Err(message) = contents.check_mission(&mission.moves) {
        let message = match other_firmware_of(args, mission, &contents) {
            Some(major) => format!(
                "{message}; it is this plan's mission as compiled for a firmware {major}.x robot: add --firmware {major} (a dry run asks no robot, and assumes 2.x)"
            ),
            None => message,
        };
        return Err(JournalError::Invalid { path: path.into(), message }.into());
    }
    let next = if contents.done { mission.moves.len() } else { contents.resume_point().next };
    let mut lines = Vec::new();
    if next < mission.moves.len() {
        lines.extend([String::new(), "B".into(), "R".into()]);
        let (prelude, n) = mission.drive.prelude();
        lines.extend(
            prelude[..n]
                .iter()
                .filter(|c| matches!(c, Command::SpeedProfile { .. }))
                .map(command_text),
        );
        lines
            .extend(mission.moves[next..].iter().map(|m| command_text(&m.command(&mission.drive))));
    }
    Ok(ResumeView { contents, next, lines })
}

/// The documented firmware, other than the one `mission` was compiled for, whose drive
/// constants make the moves of `contents` (a journal written on a robot of that firmware, read
/// by a dry run that asked no robot); `None` with `--firmware` given or if none does.
pub(super) fn other_firmware_of(
    args: &SendArgs,
    mission: &Mission,
    contents: &JournalContents,
) -> Option<u16> {
    if args.drive.firmware.is_some() {
        return None;
    }
    drive_constants::DOCUMENTED.iter().map(|f| f.major).find(|&major| {
        let mut on = args.clone();
        on.drive.firmware = Some(major);
        drive_config(&on, None).ok().is_some_and(|drive| {
            drive != mission.drive
                && compile_plan(mission.plan.clone(), drive)
                    .is_ok_and(|m| contents.check_mission(&m.moves).is_ok())
        })
    })
}

/// The `--journal` of a `--resume`, which must exist.
pub(super) fn journal_to_resume(args: &SendArgs) -> Result<&std::path::Path, SendError> {
    let Some(path) = args.journal.as_deref() else {
        return Err(SendError::Input("--resume needs --journal".into()));
    };
    if !path.exists() {
        return Err(SendError::Input(format!(
            "--resume: the journal '{}' does not exist (start the mission without --resume)",
            path.display()
        )));
    }
    Ok(path)
}
