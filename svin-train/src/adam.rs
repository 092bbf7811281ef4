//! The Adam optimizer of training and of the cost regression; its state is part of a
//! training checkpoint, so a resumed run continues exactly.

use serde::{Deserialize, Serialize};

/// Adam (Kingma & Ba) with bias correction.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Adam {
    /// Learning rate.
    pub lr: f32,
    /// First-moment decay.
    pub beta1: f32,
    /// Second-moment decay.
    pub beta2: f32,
    /// Denominator epsilon.
    pub eps: f32,
    /// First moments.
    pub m: Vec<f32>,
    /// Second moments.
    pub v: Vec<f32>,
    /// Updates taken.
    pub t: u64,
}

impl Adam {
    /// Fresh state for `n` parameters with the usual defaults (0.9, 0.999, 1e-8).
    pub fn new(n: usize, lr: f32) -> Self {
        Adam {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
        }
    }

    /// One update of `params` with gradient `grad`.
    pub fn update(&mut self, params: &mut [f32], grad: &[f32]) {
        self.t += 1;
        let bc1 = 1.0 - (self.beta1 as f64).powi(self.t.min(i32::MAX as u64) as i32);
        let bc2 = 1.0 - (self.beta2 as f64).powi(self.t.min(i32::MAX as u64) as i32);
        let step = (self.lr as f64 / bc1) as f32;
        let bc2 = bc2 as f32;
        for i in 0..params.len() {
            let g = grad[i];
            self.m[i] = self.beta1 * self.m[i] + (1.0 - self.beta1) * g;
            self.v[i] = self.beta2 * self.v[i] + (1.0 - self.beta2) * g * g;
            params[i] -= step * self.m[i] / ((self.v[i] / bc2).sqrt() + self.eps);
        }
    }
}
