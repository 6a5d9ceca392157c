//! The position sensor of `docs/drive-model.md` §6: additive Gaussian noise from a seeded generator, optional
//! quantisation to `pot_resolution`, and a moving average over the last `n_avg` samples.

use super::params::PlantParams;
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use rand_distr::{Distribution, Normal};
use std::collections::VecDeque;

/// Potentiometer plus filter; one [`Sensor::sample`] per control period.
///
/// Xoshiro256++ is used because its output for a seed is fixed by its definition (unlike
/// `StdRng`), so runs are reproducible across machines and `rand` releases.
#[derive(Debug, Clone)]
pub struct Sensor {
    noise: Option<Normal<f64>>,
    rng: Xoshiro256PlusPlus,
    resolution: Option<f64>,
    n_avg: usize,
    window: VecDeque<f64>,
}

impl Sensor {
    /// A sensor for validated parameters (`noise_sd ≥ 0`, `n_avg ≥ 1`).
    pub fn new(p: &PlantParams) -> Self {
        Self {
            noise: Normal::new(0.0, p.noise_sd)
                .ok()
                .filter(|_| p.noise_sd > 0.0),
            rng: Xoshiro256PlusPlus::seed_from_u64(p.seed),
            resolution: p.pot_resolution,
            n_avg: p.n_avg,
            window: VecDeque::with_capacity(p.n_avg),
        }
    }

    /// Samples the true position `x` and returns the filtered measurement. The first sample
    /// fills the whole window, so the filter starts without a transient.
    pub fn sample(&mut self, x: f64) -> f64 {
        let mut xm = x;
        if let Some(noise) = &self.noise {
            xm += noise.sample(&mut self.rng);
        }
        if let Some(q) = self.resolution {
            xm = (xm / q).round() * q;
        }
        if self.window.is_empty() {
            self.window.extend(std::iter::repeat_n(xm, self.n_avg));
        } else {
            self.window.pop_front();
            self.window.push_back(xm);
        }
        // Summed afresh each time (the window is short): no running-sum drift.
        self.window.iter().sum::<f64>() / self.n_avg as f64
    }
}
