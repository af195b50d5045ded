//! Learning-rate schedule: linear warm-up, then cosine decay to a floor.

/// Learning rate at `step` of `total` steps.
pub fn cosine_lr(step: usize, total: usize, base: f64, warmup: usize, floor_fraction: f64) -> f64 {
    if step < warmup {
        return base * (step + 1) as f64 / warmup as f64;
    }
    let span = total.saturating_sub(warmup).max(1);
    let t = ((step - warmup) as f64 / span as f64).min(1.0);
    let floor = base * floor_fraction;
    floor + (base - floor) * 0.5 * (1.0 + (std::f64::consts::PI * t).cos())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn when_schedule_runs_expect_warmup_peak_and_floor() {
        assert!((cosine_lr(0, 100, 1.0, 10, 0.1) - 0.1).abs() < 1e-12);
        assert!((cosine_lr(9, 100, 1.0, 10, 0.1) - 1.0).abs() < 1e-12);
        assert!((cosine_lr(10, 100, 1.0, 10, 0.1) - 1.0).abs() < 1e-12);
        assert!((cosine_lr(100, 100, 1.0, 10, 0.1) - 0.1).abs() < 1e-12);
    }
}
