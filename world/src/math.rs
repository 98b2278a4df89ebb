//! Transcendental functions through `libm`, so that everything the world
//! computes is bit-identical on every x86-64 machine (the platform's own
//! `sin`/`cos` may round differently; rapier's `enhanced-determinism` makes
//! the same choice).

/// Sine.
pub fn sin(x: f32) -> f32 {
    libm::sinf(x)
}

/// Cosine.
pub fn cos(x: f32) -> f32 {
    libm::cosf(x)
}

/// Four-quadrant arc tangent of `y / x`.
pub fn atan2(y: f32, x: f32) -> f32 {
    libm::atan2f(y, x)
}

/// Arc cosine.
pub fn acos(x: f32) -> f32 {
    libm::acosf(x)
}

/// The angle wrapped into (−π, π].
pub fn wrap_angle(a: f32) -> f32 {
    let two_pi = 2.0 * core::f32::consts::PI;
    let mut w = a - two_pi * libm::floorf((a + core::f32::consts::PI) / two_pi);
    if w <= -core::f32::consts::PI {
        w += two_pi;
    }
    w
}

/// Degrees to radians.
pub fn radians(deg: f64) -> f32 {
    (deg * core::f64::consts::PI / 180.0) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_stays_in_the_half_open_interval() {
        use core::f32::consts::PI;
        for a in [-7.0f32, -PI, -0.5, 0.0, 0.5, PI, 4.0, 13.0] {
            let w = wrap_angle(a);
            assert!(w > -PI - 1e-6 && w <= PI + 1e-6, "{a} -> {w}");
            assert!((sin(w) - sin(a)).abs() < 1e-5 && (cos(w) - cos(a)).abs() < 1e-5);
        }
    }
}
