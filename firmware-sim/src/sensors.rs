//! Simulated IR proximity, ultrasound and ambient sensors, with noise.
//!
//! **IR** (`N`). The nine horizontal IR sensors (Vishay TCRT5000 reflective sensors, Khepera III
//! manual v2.2 §3.3) sit on the body's rim, in the order of the `N` reply
//! (`khepera_protocol::text::IR_SENSOR_NAMES`); their directions, relative to the heading and
//! positive towards the robot's left, are [`IR_DIRECTIONS_DEG`]. A reading is computed from the
//! distance `d` between the rim and the first obstacle along the sensor's axis (a ray cast on the
//! map). The sensors see about 2 to 20 cm: nearer than [`IR_MIN_MM`] the receiver saturates
//! ([`MAX`]); beyond, `value = BASE + (MAX - BASE) / (1 + ((d - IR_MIN_MM) / HALF_MM)^2)`, half
//! way at [`IR_MIN_MM`] + [`HALF_MM`]; beyond [`RANGE_MM`] only the noise floor [`BASE`]. The
//! shape (a reflected intensity falling with the square of the distance) and its constants are
//! this simulator's guess: the manual gives no curve, and on a real robot the curve depends on
//! the colour and material of the obstacle, which this model does not vary. Each reading gets
//! Gaussian noise of [`IR_NOISE_COUNTS`] plus [`IR_NOISE_REL`] of its signal above the floor.
//! The two ground sensors see a uniform light floor ([`GROUND`]). Without a map every
//! horizontal sensor reads [`BASE`] (plus noise).
//!
//! **Ultrasound** (`G,n`). Five transducers on the rim (manual §3.4), directions
//! [`US_DIRECTIONS_DEG`] (n = 1..5: left 90, left 45, front, right 45, right 90). They range
//! from about 20 cm to 4 m ([`US_MIN_MM`], [`US_MAX_MM`], from the transducer). The echo is the
//! nearest obstacle within the beam, a cone of ±[`US_HALF_BEAM_DEG`] (sampled every
//! [`US_RAY_STEP_DEG`]): a wall whose normal lies within the cone returns its perpendicular
//! distance, whatever the exact heading. The distance gets Gaussian noise of [`US_NOISE_MM`]
//! plus [`US_NOISE_REL`] of the range and is reported in whole centimetres (firmware 2.x units);
//! nearer than 20 cm or beyond 4 m there is no echo. Only the transducers enabled by the
//! firmware configuration value 0 (`C,0,d<mask>`, bit n-1 = transducer n; power-on
//! [`US_DEFAULT_MASK`], the front one only, as in the manual's configuration table) measure;
//! the others answer with no echo. Specular misses and multiple echoes are not modelled.
//! A measurement takes [`US_MEASURE_US`] (the flight time of the 4 m listening window).

use crate::faults::XorShift64;
use crate::map::World;
use crate::model::Pose;

/// Number of values in an `N` or `O` reply.
pub const VALUES: usize = 11;

/// Directions of the nine horizontal IR sensors, degrees from the heading, positive to the left,
/// in reply order: back-left, left 90, left 45, front-left, front-right, right 45, right 90,
/// back-right, back.
pub const IR_DIRECTIONS_DEG: [f64; 9] =
    [135.0, 90.0, 45.0, 10.0, -10.0, -45.0, -90.0, -135.0, 180.0];

/// Largest reading (10-bit), at contact.
pub const MAX: u16 = 1023;
/// Reading with nothing in range.
pub const BASE: u16 = 12;
/// Nearer than this (mm from the rim) an IR receiver saturates.
pub const IR_MIN_MM: f64 = 20.0;
/// Distance beyond [`IR_MIN_MM`] at which the reading is about half way, mm.
pub const HALF_MM: f64 = 30.0;
/// Farthest obstacle the sensors see, mm from the rim.
pub const RANGE_MM: f64 = 200.0;
/// IR noise: standard deviation in counts, and relative to the signal above [`BASE`].
pub const IR_NOISE_COUNTS: f64 = 2.0;
/// See [`IR_NOISE_COUNTS`].
pub const IR_NOISE_REL: f64 = 0.02;
/// Ground sensor reading on the (light) floor.
pub const GROUND: u16 = 900;
/// Ambient light reading of the horizontal sensors (uniform room light).
pub const AMBIENT: u16 = 3800 >> 2;

/// Directions of the five ultrasound transducers, degrees from the heading, positive to the
/// left, for n = 1..5.
pub const US_DIRECTIONS_DEG: [f64; 5] = [90.0, 45.0, 0.0, -45.0, -90.0];
/// Nearest echo, mm from the transducer.
pub const US_MIN_MM: f64 = 200.0;
/// Farthest echo, mm from the transducer.
pub const US_MAX_MM: f64 = 4000.0;
/// Half width of the beam, degrees.
pub const US_HALF_BEAM_DEG: f64 = 15.0;
/// Angular step of the rays that sample the beam, degrees.
pub const US_RAY_STEP_DEG: f64 = 2.5;
/// Range noise, mm (standard deviation), plus [`US_NOISE_REL`] of the range.
pub const US_NOISE_MM: f64 = 5.0;
/// See [`US_NOISE_MM`].
pub const US_NOISE_REL: f64 = 0.005;
/// Transducers enabled at power-on (bit n-1 = transducer n): the front one.
pub const US_DEFAULT_MASK: u16 = 0b00100;
/// Time one ultrasound measurement takes, µs: 2 × 4 m at 343 m/s, rounded up.
pub const US_MEASURE_US: u64 = 25_000;

/// The value a sensor reports for an obstacle `d_mm` from the rim (`None`: nothing in range),
/// without noise.
pub fn ir_value(d_mm: Option<f64>) -> u16 {
    libm::round(ir_signal(d_mm)) as u16
}

fn ir_signal(d_mm: Option<f64>) -> f64 {
    match d_mm {
        None => BASE as f64,
        Some(d) if d >= RANGE_MM => BASE as f64,
        Some(d) => {
            let d = (d - IR_MIN_MM).max(0.0) / HALF_MM;
            (BASE as f64 + (MAX - BASE) as f64 / (1.0 + d * d)).min(MAX as f64)
        }
    }
}

/// Sensor noise: `None` reads exact values.
pub type Noise<'a> = Option<&'a mut XorShift64>;

fn noisy_ir(signal: f64, noise: &mut Noise<'_>) -> u16 {
    let v = match noise {
        Some(rng) => {
            let sd = IR_NOISE_COUNTS + IR_NOISE_REL * (signal - BASE as f64);
            signal + sd * rng.gaussian()
        }
        None => signal,
    };
    libm::round(v.clamp(0.0, MAX as f64)) as u16
}

/// The 11 proximity values of `N` for a robot of radius `body_radius_mm` at `pose`.
pub fn proximity(
    world: Option<&World<'_>>,
    pose: &Pose,
    body_radius_mm: f64,
    mut noise: Noise<'_>,
) -> [u16; VALUES] {
    let mut out = [BASE; VALUES];
    out[9] = GROUND;
    out[10] = GROUND;
    for (slot, dir) in out.iter_mut().zip(IR_DIRECTIONS_DEG) {
        // Robot-left is towards -heading in the image frame (y down).
        let angle = pose.heading - dir.to_radians();
        let d = world.and_then(|w| {
            w.ray_distance_mm(pose.x_mm, pose.y_mm, angle, body_radius_mm + RANGE_MM)
                .map(|d| d - body_radius_mm)
        });
        *slot = noisy_ir(ir_signal(d), &mut noise);
    }
    out
}

/// The echo distance of transducer `n` (1..=5), mm from the transducer, before noise: the
/// nearest obstacle within the beam, or `None` if it is nearer than [`US_MIN_MM`] or beyond
/// [`US_MAX_MM`].
pub fn ultrasound_range_mm(
    world: &World<'_>,
    pose: &Pose,
    body_radius_mm: f64,
    n: u8,
) -> Option<f64> {
    let dir = US_DIRECTIONS_DEG[usize::from(n.clamp(1, 5) - 1)].to_radians();
    let axis = pose.heading - dir;
    let rays = libm::round(US_HALF_BEAM_DEG / US_RAY_STEP_DEG) as i32;
    let mut nearest: Option<f64> = None;
    for k in -rays..=rays {
        let a = axis + (k as f64 * US_RAY_STEP_DEG).to_radians();
        // From the transducer on the rim, along the ray.
        let (sx, sy) = (
            pose.x_mm + body_radius_mm * libm::cos(axis),
            pose.y_mm + body_radius_mm * libm::sin(axis),
        );
        if let Some(d) = world.ray_distance_mm(sx, sy, a, US_MAX_MM) {
            nearest = Some(nearest.map_or(d, |n: f64| n.min(d)));
        }
    }
    nearest.filter(|&d| (US_MIN_MM..=US_MAX_MM).contains(&d))
}

/// The echo of transducer `n` in cm (firmware units), with noise; `None`: no echo.
pub fn ultrasound_cm(
    world: Option<&World<'_>>,
    pose: &Pose,
    body_radius_mm: f64,
    n: u8,
    noise: Noise<'_>,
) -> Option<u16> {
    let d = ultrasound_range_mm(world?, pose, body_radius_mm, n)?;
    let d = match noise {
        Some(rng) => d + (US_NOISE_MM + US_NOISE_REL * d) * rng.gaussian(),
        None => d,
    };
    (US_MIN_MM..=US_MAX_MM).contains(&d).then(|| libm::round(d / 10.0) as u16)
}

/// The 11 ambient values of `O` (uniform lighting).
pub fn ambient() -> [u16; VALUES] {
    let mut out = [AMBIENT; VALUES];
    out[9] = GROUND;
    out[10] = GROUND;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ir_curve_is_monotone_and_bounded() {
        assert_eq!(ir_value(Some(0.0)), MAX);
        assert_eq!(ir_value(Some(-3.0)), MAX);
        assert_eq!(ir_value(Some(IR_MIN_MM)), MAX, "saturated below 2 cm");
        assert_eq!(ir_value(None), BASE);
        assert_eq!(ir_value(Some(RANGE_MM)), BASE);
        let mut prev = MAX;
        for mm in 1..200 {
            let v = ir_value(Some(mm as f64));
            assert!(v <= prev);
            prev = v;
        }
        let half = ir_value(Some(IR_MIN_MM + HALF_MM));
        assert!((500..530).contains(&half), "{half}");
    }

    #[test]
    fn ir_noise_is_seeded_and_of_the_stated_size() {
        let mut rng = XorShift64::new(3);
        let s = ir_signal(Some(50.0));
        let n = 4000;
        let xs: std::vec::Vec<f64> =
            (0..n).map(|_| noisy_ir(s, &mut Some(&mut rng)) as f64).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        let want = IR_NOISE_COUNTS + IR_NOISE_REL * (s - BASE as f64);
        // Rounding to whole counts adds 1/12 count² of variance.
        let want = (want * want + 1.0 / 12.0).sqrt();
        assert!((mean - s).abs() < 0.5, "{mean} vs {s}");
        assert!((sd - want).abs() < 0.1 * want, "{sd} vs {want}");
    }
}
