//! The work the firmware measures. Phase 1 placeholder: a fixed workload of the core's numeric
//! kernels, replaced by the release-timing decision.
use cortex_m_semihosting::hprintln;
use cropdust_core::Real;

/// What the firmware reports.
pub struct Report {
    sum: f32,
}

impl Report {
    pub fn print(&self) {
        hprintln!("decision: placeholder {} ({:#010x})", self.sum, self.sum.to_bits());
    }
}

/// Runs the workload.
pub fn run() -> Result<Report, cropdust_core::Error> {
    let mut sum = 0.0_f32;
    let mut x = 0.5_f32;
    for _ in 0..1000 {
        sum += x.fast_pow(0.646) + x.sqrt();
        x += 0.01;
    }
    Ok(Report { sum })
}
