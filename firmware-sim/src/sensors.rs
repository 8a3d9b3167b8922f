//! Simulated IR proximity and ambient sensors.
//!
//! The nine horizontal IR sensors sit on the body's rim, in the order of the `N` reply
//! (`khepera_protocol::text::IR_SENSOR_NAMES`); their directions, relative to the heading and
//! positive towards the robot's left, are [`IR_DIRECTIONS_DEG`]. A reading is computed from the
//! distance `d` between the rim and the first obstacle along the sensor's axis (a ray cast on the
//! map): `value = BASE + (MAX - BASE) / (1 + (d / HALF_MM)^2)`, so 1023 at contact, about half at
//! [`HALF_MM`], and [`BASE`] (the noise floor) beyond [`RANGE_MM`]. The two ground sensors see a
//! uniform light floor ([`GROUND`]). Without a map every horizontal sensor reads [`BASE`].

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
/// Distance from the rim at which the reading is about half way, mm.
pub const HALF_MM: f64 = 30.0;
/// Farthest obstacle the sensors see, mm from the rim.
pub const RANGE_MM: f64 = 200.0;
/// Ground sensor reading on the (light) floor.
pub const GROUND: u16 = 900;
/// Ambient light reading of the horizontal sensors (uniform room light).
pub const AMBIENT: u16 = 3800 >> 2;

/// The value a sensor reports for an obstacle `d_mm` from the rim (`None`: nothing in range).
pub fn ir_value(d_mm: Option<f64>) -> u16 {
    match d_mm {
        None => BASE,
        Some(d) if d >= RANGE_MM => BASE,
        Some(d) => {
            let d = d.max(0.0) / HALF_MM;
            let v = BASE as f64 + (MAX - BASE) as f64 / (1.0 + d * d);
            (libm::round(v) as u16).min(MAX)
        }
    }
}

/// The 11 proximity values of `N` for a robot of radius `body_radius_mm` at `pose`.
pub fn proximity(world: Option<&World<'_>>, pose: &Pose, body_radius_mm: f64) -> [u16; VALUES] {
    let mut out = [BASE; VALUES];
    out[9] = GROUND;
    out[10] = GROUND;
    let Some(world) = world else {
        return out;
    };
    for (slot, dir) in out.iter_mut().zip(IR_DIRECTIONS_DEG) {
        // Robot-left is towards -heading in the image frame (y down).
        let angle = pose.heading - dir.to_radians();
        let d = world
            .ray_distance_mm(pose.x_mm, pose.y_mm, angle, body_radius_mm + RANGE_MM)
            .map(|d| d - body_radius_mm);
        *slot = ir_value(d);
    }
    out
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
        assert_eq!(ir_value(None), BASE);
        assert_eq!(ir_value(Some(RANGE_MM)), BASE);
        let mut prev = MAX;
        for mm in 1..200 {
            let v = ir_value(Some(mm as f64));
            assert!(v <= prev);
            prev = v;
        }
        let half = ir_value(Some(HALF_MM));
        assert!((500..530).contains(&half), "{half}");
    }
}
