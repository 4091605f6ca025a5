//! The chapter 3 fits and noise levels, recomputed from the thesis' own tables.

use quad_sensors::{GyroConfig, fit_scale_offset, pooled_std_dev};

// Table 3.2: real X, real Y, Kinect X, Kinect Y, X_std, Y_std (m).
const MID: [f64; 6] = [2.799, 2.923, 2.799, 2.923, 0.038, 0.012];
const LEFT_RIGHT: [[f64; 6]; 6] = [
    [2.403, 2.923, 2.371, 2.967, 0.029, 0.014],
    [1.977, 2.923, 2.025, 2.901, 0.012, 0.028],
    [1.641, 2.923, 1.767, 2.878, 0.019, 0.067],
    [3.160, 2.923, 3.139, 2.893, 0.013, 0.020],
    [3.561, 2.923, 3.487, 2.853, 0.019, 0.051],
    [3.936, 2.923, 3.722, 3.017, 0.046, 0.128],
];
const BACK_FRONT: [[f64; 6]; 6] = [
    [2.799, 3.228, 2.813, 3.214, 0.029, 0.054],
    [2.799, 3.533, 2.822, 3.661, 0.013, 0.025],
    [2.799, 3.837, 2.782, 4.117, 0.007, 0.040],
    [2.799, 2.618, 2.884, 2.577, 0.002, 0.010],
    [2.799, 2.313, 2.861, 2.039, 0.005, 0.006],
    [2.799, 2.009, 2.833, 1.531, 0.005, 0.036],
];

fn column(rows: &[[f64; 6]], c: usize) -> Vec<f64> {
    core::iter::once(MID[c])
        .chain(rows.iter().map(|r| r[c]))
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn kinect_x_fit_reproduces_eq_3_10() {
    // "data from left to right": Mid, Left1-3, Right1-3.
    let f = fit_scale_offset(&column(&LEFT_RIGHT, 0), &column(&LEFT_RIGHT, 2)).unwrap();
    // Equation 3.10 prints alpha = -0.1153 and 0.297; the table gives -0.11562 and 0.29785.
    // The gap (3e-4, 8e-4) is beyond the printed rounding (5e-5, 5e-4), so the tolerance is
    // 1e-3 (1 mm over the 4 m range, far below the 25 mm noise); see the errata.
    approx::assert_abs_diff_eq!(f.scale, 1.0 - 0.1153, epsilon = 1e-3);
    approx::assert_abs_diff_eq!(f.offset, 0.297, epsilon = 1e-3);
    approx::assert_abs_diff_eq!(f.scale, 0.884_38, epsilon = 1e-5);
    approx::assert_abs_diff_eq!(f.offset, 0.297_85, epsilon = 1e-5);
    assert!(f.line.r_squared > 0.99);
}

#[test]
fn kinect_y_fit_reproduces_eq_3_10() {
    // "back to front": Mid, Back1-3, Front1-3.
    let f = fit_scale_offset(&column(&BACK_FRONT, 1), &column(&BACK_FRONT, 3)).unwrap();
    // Printed to 4 decimals. The table gives 1.36380 and -1.12040: the printed values are
    // one unit in the last place below them (truncated, not rounded), so the tolerance is
    // 1.5 units in the last place: it still fails for any fit that differs in the third decimal.
    approx::assert_abs_diff_eq!(f.scale, 1.3637, epsilon = 1.5e-4);
    approx::assert_abs_diff_eq!(f.offset, -1.1203, epsilon = 1.5e-4);
    approx::assert_abs_diff_eq!(f.scale, 1.363_80, epsilon = 1e-5);
    approx::assert_abs_diff_eq!(f.offset, -1.120_40, epsilon = 1e-5);
}

#[test]
fn kinect_x_sigma_follows_from_table_3_2() {
    // sigma_x = 0.025 is the mean of X_std over the rows the x fit used.
    approx::assert_abs_diff_eq!(mean(&column(&LEFT_RIGHT, 4)), 0.025, epsilon = 5e-4);
}

#[test]
fn kinect_y_sigma_does_not_follow_from_table_3_2() {
    // The same method on the y-fit rows gives 0.026, all rows 0.038; 0.007 follows from
    // neither (it is near the smallest single Y_std, 0.006).
    let y_bf = mean(&column(&BACK_FRONT, 5));
    approx::assert_abs_diff_eq!(y_bf, 0.0261, epsilon = 1e-4);
    let mut all = column(&LEFT_RIGHT, 5);
    all.extend(BACK_FRONT.iter().map(|r| r[5]));
    approx::assert_abs_diff_eq!(mean(&all), 0.0378, epsilon = 1e-4);
    assert!((y_bf - 0.007).abs() > 0.01);
    // Pooled as a noise (RMS), the y-fit rows give 0.031.
    approx::assert_abs_diff_eq!(
        pooled_std_dev(&column(&BACK_FRONT, 5)).unwrap(),
        0.0310,
        epsilon = 1e-4
    );
}

// Table 3.5: true height, average output, standard deviation (m).
const ALT: [[f64; 3]; 7] = [
    [0.0, 0.2603, 0.00045],
    [0.2, 0.2719, 0.00019],
    [0.26, 0.2650, 0.0002],
    [0.4, 0.4544, 0.0032],
    [0.6, 0.7014, 0.0014],
    [0.8, 0.9261, 0.0007],
    [1.0, 1.1826, 0.0013],
];

#[test]
fn altimeter_fit_reproduces_eq_3_13_from_the_threshold_up() {
    let rows = &ALT[2..]; // h >= 0.26, the threshold row included
    let h: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let a: Vec<f64> = rows.iter().map(|r| r[1]).collect();
    let f = fit_scale_offset(&h, &a).unwrap();
    // Printed to 4 decimals: half a unit in the last place.
    approx::assert_abs_diff_eq!(f.scale, 1.2256, epsilon = 5e-5);
    approx::assert_abs_diff_eq!(f.offset, -0.0441, epsilon = 5e-5);
}

#[test]
fn altimeter_fit_strictly_above_threshold_differs() {
    // The text says the fit is for h > 0.26; without the threshold row it is 1.2047 h - 0.0271.
    let rows = &ALT[3..];
    let h: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let a: Vec<f64> = rows.iter().map(|r| r[1]).collect();
    let f = fit_scale_offset(&h, &a).unwrap();
    approx::assert_abs_diff_eq!(f.scale, 1.2047, epsilon = 1e-4);
    approx::assert_abs_diff_eq!(f.offset, -0.0271, epsilon = 1e-4);
}

#[test]
fn altimeter_sigmas_against_table_3_5() {
    // Linear branch: mean of the four std above the threshold, 0.00165, prints as 0.0017.
    let high: Vec<f64> = ALT[3..].iter().map(|r| r[2]).collect();
    approx::assert_abs_diff_eq!(mean(&high), 0.0017, epsilon = 5e-5);
    // Low branch: 0.0002 is the mean of the 0.2 and 0.26 rows only; with h = 0 it is 0.00028.
    approx::assert_abs_diff_eq!(mean(&[ALT[1][2], ALT[2][2]]), 0.0002, epsilon = 1e-5);
    let low: Vec<f64> = ALT[..3].iter().map(|r| r[2]).collect();
    approx::assert_abs_diff_eq!(mean(&low), 0.00028, epsilon = 1e-6);
    // Floor output 0.27: the mean of the low rows is 0.2657.
    let floor: Vec<f64> = ALT[..3].iter().map(|r| r[1]).collect();
    approx::assert_abs_diff_eq!(mean(&floor), 0.2657, epsilon = 1e-4);
}

#[test]
fn table_3_3_white_noise_sigma_follows_from_arw() {
    // sigma_n = ARW / sqrt(dt) at 25 Hz (equation 3.11): 0.00125, 0.0015, 0.0009.
    let c = GyroConfig::thesis();
    for (axis, printed) in c.axes.iter().zip([0.00125f32, 0.0015, 0.0009]) {
        let p = axis.per_sample(0.04).unwrap();
        approx::assert_relative_eq!(p.white_std_rad_s, printed, max_relative = 1e-5);
    }
}

#[test]
fn table_3_3_walk_sigma_roll_does_not_follow() {
    // sigma_b = BS sqrt(dt / tau) at 25 Hz (equation 3.12).
    let c = GyroConfig::thesis();
    let walk: Vec<f32> = c
        .axes
        .iter()
        .map(|a| a.per_sample(0.04).unwrap().walk_step_std_rad_s)
        .collect();
    // Pitch and yaw follow (printed to 3 significant digits).
    approx::assert_relative_eq!(walk[1], 2.66e-5, max_relative = 2e-3);
    approx::assert_relative_eq!(walk[2], 1.50e-5, max_relative = 2e-3);
    // Roll: 0.00012 sqrt(0.04 / 30) = 4.38e-6, not the printed 9.13e-6 ...
    approx::assert_relative_eq!(walk[0], 4.38e-6, max_relative = 2e-3);
    assert!((walk[0] / 9.13e-6 - 1.0).abs() > 0.5);
    // ... which is the ARW put in place of BS: 0.00025 sqrt(0.04 / 30).
    approx::assert_relative_eq!(
        0.00025f32 * (0.04f32 / 30.0).sqrt(),
        9.13e-6,
        max_relative = 2e-3
    );
}

#[test]
fn thrust_and_drag_gear_conversions_follow() {
    // Section 3.2.3: propeller to motor coefficients with the 8:68 gear.
    let g2 = (8.0f64 / 68.0).powi(2);
    approx::assert_relative_eq!(9.14e-6 * g2, 1.27e-7, max_relative = 5e-3);
    approx::assert_relative_eq!(2.38e-9 * g2, 3.29e-11, max_relative = 5e-3);
}

#[test]
fn motor_speed_line_through_the_quoted_range_starts_at_10184_rpm() {
    // Section 3.2.3: the fitted line maps commands 56 and 511 to 13527 and 40690 motor RPM;
    // the same line meets command 0 at 10184 RPM, not the quoted start speed of 10340 RPM.
    let f = quad_sensors::fit_motor_speed(
        &[56.0, 283.5, 511.0],
        &[13527.0, (13527.0 + 40690.0) / 2.0, 40690.0],
    )
    .unwrap();
    approx::assert_abs_diff_eq!(f.rad_s_per_count, 59.699, epsilon = 1e-3);
    approx::assert_abs_diff_eq!(f.start_speed_rad_s, 10183.9, epsilon = 0.1);
    assert!((f.start_speed_rad_s - 10340.0).abs() > 100.0);
}
