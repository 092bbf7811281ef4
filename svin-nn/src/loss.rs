//! The training loss of the paper (Eq. 7): softmax cross-entropy of the Q values of a
//! labelled state against the demonstrated action. Training descends it; evaluation reports
//! its mean on held-out states.

/// Softmax cross-entropy of `q` (-inf = invalid) against `label`: (loss, dloss/dq).
pub fn cross_entropy(q: &[f32; 9], label: usize) -> (f64, [f32; 9]) {
    let m = q.iter().cloned().fold(f32::NEG_INFINITY, f32::max) as f64;
    let mut z = 0.0f64;
    for &v in q {
        if v > f32::NEG_INFINITY {
            z += (v as f64 - m).exp();
        }
    }
    let lse = m + z.ln();
    let mut g = [0.0f32; 9];
    for a in 0..9 {
        if q[a] > f32::NEG_INFINITY {
            g[a] = ((q[a] as f64 - lse).exp()) as f32;
        }
    }
    g[label] -= 1.0;
    (lse - q[label] as f64, g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_entropy_gradient_sums_to_zero_and_masks() {
        let q = [0.5, 1.0, f32::NEG_INFINITY, -0.3, 2.0, 0.0, 0.1, 0.2, 0.3];
        let (l, g) = cross_entropy(&q, 4);
        assert!(l > 0.0);
        assert_eq!(g[2], 0.0);
        assert!(g.iter().sum::<f32>().abs() < 1e-6);
        assert!(g[4] < 0.0);
    }
}
