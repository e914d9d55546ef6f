//! Classical explicit Runge-Kutta method of order 4: the reference for small steps.

use super::system::OdeSystem;

/// Workspace of the method; reused from step to step so stepping never allocates.
#[derive(Clone, Debug, Default)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    /// The states of the four stages of the last step (for quadratures).
    stages: [Vec<f64>; 4],
}

/// Nodes and weights of the four stages.
const NODES: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
const WEIGHTS: [f64; 4] = [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0];

impl Rk4 {
    /// Advances `x` from `t` to `t + h` in place.
    pub fn step<S: OdeSystem + ?Sized>(&mut self, system: &S, t: f64, x: &mut [f64], h: f64) {
        let n = x.len();
        for v in [&mut self.k1, &mut self.k2, &mut self.k3, &mut self.k4] {
            v.resize(n, 0.0);
        }
        let [s1, s2, s3, s4] = &mut self.stages;
        for v in [&mut *s1, &mut *s2, &mut *s3, &mut *s4] {
            v.resize(n, 0.0);
        }
        s1.copy_from_slice(x);
        system.derivatives(t, s1, &mut self.k1);
        for i in 0..n {
            s2[i] = x[i] + 0.5 * h * self.k1[i];
        }
        system.derivatives(t + 0.5 * h, s2, &mut self.k2);
        for i in 0..n {
            s3[i] = x[i] + 0.5 * h * self.k2[i];
        }
        system.derivatives(t + 0.5 * h, s3, &mut self.k3);
        for i in 0..n {
            s4[i] = x[i] + h * self.k3[i];
        }
        system.derivatives(t + h, s4, &mut self.k4);
        for i in 0..n {
            x[i] += h / 6.0 * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
    }

    /// (node, weight, stage state) of the last step, for quadratures with the method's weights.
    pub fn stages(&self) -> impl Iterator<Item = (f64, f64, &[f64])> {
        NODES.iter().zip(WEIGHTS).zip(&self.stages).map(|((&c, b), y)| (c, b, &y[..]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x' = lambda*x, and a harmonic oscillator.
    struct Decay(f64);
    impl OdeSystem for Decay {
        fn dimension(&self) -> usize {
            1
        }
        fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = self.0 * x[0];
        }
    }

    #[test]
    fn one_step_matches_the_fourth_order_taylor_polynomial() {
        let (lambda, h) = (-3.0, 0.1);
        let mut x = [1.0];
        Rk4::default().step(&Decay(lambda), 0.0, &mut x, h);
        let z: f64 = lambda * h;
        let taylor = 1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0;
        assert!((x[0] - taylor).abs() < 1e-15);
    }

    #[test]
    fn global_error_falls_with_the_fourth_power_of_the_step() {
        let err = |n: usize| {
            let mut x = [1.0];
            let mut rk = Rk4::default();
            let h = 1.0 / n as f64;
            for i in 0..n {
                rk.step(&Decay(-2.0), i as f64 * h, &mut x, h);
            }
            (x[0] - (-2.0f64).exp()).abs()
        };
        let ratio = err(20) / err(40);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }
}
