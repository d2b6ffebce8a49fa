use super::*;

#[test]
fn pitch_yaw_roll_is_the_product_of_axis_rotations() {
    let phi = [0.3f64, -0.5, 1.1];
    let (rx, ry, rz) = (
        nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), phi[0]),
        nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), phi[1]),
        nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), phi[2]),
    );
    let product = (rx * ry * rz).into_inner();
    assert!((product - pitch_yaw_roll(phi)).abs().max() < 1e-12);
}
