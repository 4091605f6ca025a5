//! Wind: the deterministic parts, and the Dryden turbulence's spectrum against MIL-F-8785C's.

use approx::assert_relative_eq;
use core::f64::consts::PI;
use nalgebra::Vector3;
use quad_dynamics::{
    CosineGust, DrydenConfig, DrydenTurbulence, W20_LIGHT_M_S, Wind, WindError, WindStep,
};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

/// In-place iterative radix-2 FFT of (re, im), length a power of two.
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -2.0 * PI / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (ang * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + len / 2);
                let tr = re[b] * c - im[b] * s;
                let ti = re[b] * s + im[b] * c;
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len <<= 1;
    }
}

#[test]
fn fft_matches_the_direct_dft() {
    let x: Vec<f64> = (0..16).map(|k| ((k * k) as f64 * 0.37).sin()).collect();
    let (mut re, mut im) = (x.clone(), vec![0.0; 16]);
    fft(&mut re, &mut im);
    for f in 0..16 {
        let (mut a, mut b) = (0.0, 0.0);
        for (k, xk) in x.iter().enumerate() {
            let ph = -2.0 * PI * (f * k) as f64 / 16.0;
            a += xk * ph.cos();
            b += xk * ph.sin();
        }
        assert_relative_eq!(re[f], a, epsilon = 1e-12);
        assert_relative_eq!(im[f], b, epsilon = 1e-12);
    }
}

/// The generated turbulence's power spectral density (Welch: Hann window, non-overlapping
/// segments of 2^14 samples at 100 Hz, 320 segments = 14.6 h of turbulence after a settling
/// minute) lies within 1 dB of the analytic Dryden PSD from 0.05 to 5 Hz, in bands of a sixth
/// of a decade (the estimate and the analytic PSD both summed over the band's bins).
///
/// Tolerance versus the estimate's variance: the segments are independent (no overlap), so the
/// band estimate's standard error is the spread of the per-segment band estimates over
/// sqrt(320); the test also asserts that 1 dB (the -20.6 % side) is at least four standard
/// errors in every band, so a pass is not luck and a real 1 dB error would not hide in noise.
/// The bias of a Hann-windowed periodogram on the steepest slope (u, falling as f^-2 at the
/// lowest band, 8 bins wide) is of the order (bin / f)^2, about 1 % (0.05 dB); aliasing at
/// 5 Hz with 100 Hz sampling adds about 0.7 % (0.03 dB).
#[test]
fn dryden_psd_is_within_1_db_of_mil_f_8785c() {
    let config = DrydenConfig {
        altitude_m: 5.0,
        wind_speed_20ft_m_s: W20_LIGHT_M_S,
        airspeed_m_s: 3.0,
    };
    let dt = 0.01;
    let fs = 1.0 / dt;
    let n = 1 << 14;
    let segments = 320;
    let mut d = DrydenTurbulence::new(config, dt).unwrap();
    let mut rng = Pcg64::new(0x00d0_7d3e, 0x0a02_bdbf_7bb3_c0a7);
    let mut white = || {
        let mut w = [0.0; 5];
        for x in &mut w {
            *x = StandardNormal.sample(&mut rng);
        }
        w
    };
    for _ in 0..6000 {
        d.step(&white());
    }
    let window: Vec<f64> = (0..n)
        .map(|k| 0.5 * (1.0 - (2.0 * PI * k as f64 / n as f64).cos()))
        .collect();
    let w2: f64 = window.iter().map(|w| w * w).sum();
    // Band edges: 0.05 Hz times 10^(k/6), k = 0..=12 (up to 5 Hz).
    let edges: Vec<f64> = (0..=12)
        .map(|k| 0.05 * 10f64.powf(k as f64 / 6.0))
        .collect();
    let bins_of = |lo: f64, hi: f64| {
        let a = (lo * n as f64 / fs).ceil() as usize;
        let b = (hi * n as f64 / fs).floor() as usize;
        a..=b
    };
    // per_segment[axis][band] = list of per-segment band sums.
    let mut per_segment: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); 12]; 3];
    let mut buf = vec![[0.0; 3]; n];
    for _ in 0..segments {
        for b in buf.iter_mut() {
            let g = d.step(&white());
            *b = [g.x, g.y, g.z];
        }
        for axis in 0..3 {
            let mut re: Vec<f64> = (0..n).map(|k| buf[k][axis] * window[k]).collect();
            let mut im = vec![0.0; n];
            fft(&mut re, &mut im);
            for band in 0..12 {
                // One-sided PSD in (m/s)^2/Hz: 2 |X|^2 / (fs sum w^2).
                let sum: f64 = bins_of(edges[band], edges[band + 1])
                    .map(|k| 2.0 * (re[k] * re[k] + im[k] * im[k]) / (fs * w2))
                    .sum();
                per_segment[axis][band].push(sum);
            }
        }
    }
    for (axis, bands) in per_segment.iter().enumerate() {
        for (band, v) in bands.iter().enumerate() {
            let analytic: f64 = bins_of(edges[band], edges[band + 1])
                .map(|k| config.psd_m2_s2_per_hz(k as f64 * fs / n as f64)[axis])
                .sum();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (v.len() - 1) as f64;
            let rel_se = (var / v.len() as f64).sqrt() / mean;
            let db = 10.0 * (mean / analytic).log10();
            if std::env::var_os("DRYDEN_PRINT").is_some() {
                eprintln!(
                    "axis {axis} band {:.3} Hz: {db:+.3} dB, se {:.2} %",
                    edges[band],
                    100.0 * rel_se
                );
            }
            assert!(
                db.abs() < 1.0,
                "axis {axis}, band {:.3}-{:.3} Hz: {db:.2} dB (standard error {:.1} %)",
                edges[band],
                edges[band + 1],
                100.0 * rel_se
            );
            assert!(
                4.0 * rel_se < 0.206,
                "axis {axis}, band {band}: standard error {:.1} % too large for a 1 dB test",
                100.0 * rel_se
            );
        }
    }
}

/// The stationary variance of the sampled process is the continuous sigma^2 (the exact
/// discretisation), checked at a coarse step where a naive Euler discretisation would be off.
#[test]
fn dryden_variance_is_sigma_squared_at_any_step() {
    let config = DrydenConfig {
        altitude_m: 5.0,
        wind_speed_20ft_m_s: W20_LIGHT_M_S,
        airspeed_m_s: 3.0,
    };
    let sigma = config.scales().sigma_m_s;
    let mut d = DrydenTurbulence::new(config, 0.5).unwrap();
    let mut rng = Pcg64::new(7, 0x0a02_bdbf_7bb3_c0a7);
    let mut sum2 = [0.0; 3];
    let steps = 400_000;
    for k in 0..steps + 1000 {
        let mut w = [0.0; 5];
        for x in &mut w {
            *x = StandardNormal.sample(&mut rng);
        }
        let g = d.step(&w);
        if k >= 1000 {
            for i in 0..3 {
                sum2[i] += g[i] * g[i];
            }
        }
    }
    for i in 0..3 {
        // Correlated samples (T_u = 8 s at 0.5 s steps): about 400000 / 30 independent ones,
        // a relative standard error near 1.2 % on the variance; 5 % is four of them.
        assert_relative_eq!(
            sum2[i] / steps as f64,
            sigma[i] * sigma[i],
            max_relative = 0.05
        );
    }
}

#[test]
fn deterministic_wind_parts() {
    let gust = CosineGust {
        start_s: 1.0,
        duration_s: 2.0,
        peak_m_s: Vector3::new(0.0, 4.0, 0.0),
    };
    assert_relative_eq!(gust.at(1.5).y, 2.0, epsilon = 1e-12); // (1 - cos(pi/2)) / 2
    assert_eq!(gust.at(3.01), Vector3::zeros());
    let w = Wind {
        constant_m_s: Vector3::new(1.0, 0.0, 0.0),
        step: Some(WindStep {
            time_s: 5.0,
            change_m_s: Vector3::new(-1.0, 0.0, 0.5),
        }),
        gust: Some(gust),
    };
    assert_eq!(w.at(4.999), Vector3::new(1.0, 0.0, 0.0));
    assert_eq!(w.at(5.0), Vector3::new(0.0, 0.0, 0.5));
    assert_relative_eq!(w.at(2.0), Vector3::new(1.0, 4.0, 0.0), epsilon = 1e-12);
    assert!(Wind::still().is_still() && !w.is_still());
    let bad = Wind {
        gust: Some(CosineGust {
            duration_s: 0.0,
            ..gust
        }),
        ..w
    };
    assert_eq!(bad.validate(), Err(WindError::Time));
    let slow = DrydenConfig {
        altitude_m: 1.0,
        wind_speed_20ft_m_s: 1.0,
        airspeed_m_s: 0.0,
    };
    assert_eq!(
        DrydenTurbulence::new(slow, 0.01).err(),
        Some(WindError::Airspeed)
    );
}
