//! What each piston of the per-piston pump has at a time t and an eccentricity E that does not
//! depend on its chamber's content: the angle's cosine and sine (2.47), the port openings
//! (2.45)-(2.46), the chamber volume and the leak's conductance (3.2). The stage solves, the
//! right-hand sides and the partial derivatives of one stage all ask for them at the same t,
//! most of them at the same E: [`PistonGeometry`] keeps the last set and recomputes it only
//! when its key changes. It is derived data, not state: recomputed from (t, E) with the same
//! operations, it gives the same bits whether it was kept or not.

use crate::model::params::Parameters;
use crate::model::pump::leakage::PistonLeakage;
use std::cell::{Ref, RefCell};

/// One piston at (t, E).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PistonAt {
    /// cos and sin of theta_i = omega*t + 2*pi*i/N (2.47).
    pub cos: f64,
    pub sin: f64,
    /// The port openings to sides A and B in 0..1 (2.45)-(2.46).
    pub open_a: f64,
    pub open_b: f64,
    /// The chamber volume V_i [m3] at E (2.47).
    pub volume: f64,
    /// The leak's conductance Q/dp [m3/(s.Pa)] at the piston position -E*cos(theta_i) (3.2).
    pub leak_conductance: f64,
}

/// The pistons at the last (t, E) asked for, keyed by the bits of every value they follow
/// from, so that a kept set can only be used where recomputing it would give the same bits.
#[derive(Debug, Default)]
pub struct PistonGeometry(RefCell<Kept>);

#[derive(Debug, Default)]
struct Kept {
    /// t, the shaft speed, the port and gap angles; None: nothing kept.
    angle_key: Option<[u64; 4]>,
    /// E, Emax, the piston area and the dead volume, with the angle part; None: not kept.
    eccentricity_key: Option<[u64; 4]>,
    /// The leak model the conductances are of.
    leakage: Option<PistonLeakage>,
    pistons: Vec<PistonAt>,
}

impl PistonGeometry {
    /// The pistons at (t, E) for the parameters `p`, the phases (cos, sin) of 2*pi*i/N and the
    /// leak model `leakage`: the kept set where its key matches, else recomputed.
    pub fn at(
        &self,
        p: &Parameters,
        phases: &[(f64, f64)],
        leakage: &PistonLeakage,
        t: f64,
        e: f64,
    ) -> Ref<'_, [PistonAt]> {
        {
            let mut kept = self.0.borrow_mut();
            kept.refresh(p, phases, leakage, t, e);
        }
        Ref::map(self.0.borrow(), |kept| kept.pistons.as_slice())
    }
}

impl Kept {
    fn refresh(&mut self, p: &Parameters, phases: &[(f64, f64)], leakage: &PistonLeakage, t: f64, e: f64) {
        let pistons = &p.pistons;
        let omega = p.pump.speed;
        let angle_key = [t, omega, pistons.port_angle, pistons.gap_angle].map(f64::to_bits);
        if self.angle_key != Some(angle_key) || self.pistons.len() != phases.len() {
            self.pistons.resize(phases.len(), PistonAt::default());
            let angle = (omega * t).rem_euclid(std::f64::consts::TAU);
            let (s0, c0) = angle.sin_cos();
            for (at, &(cp, sp)) in self.pistons.iter_mut().zip(phases) {
                // theta_i = omega*t + 2*pi*i/N by the angle-addition formulas.
                let (cos, sin) = (c0 * cp - s0 * sp, s0 * cp + c0 * sp);
                let (open_a, open_b) = pistons.openings(sin);
                at.cos = cos;
                at.sin = sin;
                at.open_a = open_a;
                at.open_b = open_b;
            }
            self.angle_key = Some(angle_key);
            self.eccentricity_key = None;
        }
        let (sp, e_max) = (p.pump.piston_area, p.carriage.e_max);
        let eccentricity_key = [e, e_max, sp, pistons.dead_volume].map(f64::to_bits);
        if self.eccentricity_key != Some(eccentricity_key) || self.leakage.as_ref() != Some(leakage) {
            for at in self.pistons.iter_mut() {
                let stroke = -e * at.cos;
                at.volume = pistons.chamber(sp, e_max, e, 0.0, 0.0, (at.cos, at.sin)).0;
                at.leak_conductance = leakage.leakage_partials(stroke, 1.0).d_dp;
            }
            self.eccentricity_key = Some(eccentricity_key);
            self.leakage = Some(leakage.clone());
        }
    }
}

/// A copy keeps nothing: the context it belongs to may be changed after the copy.
impl Clone for PistonGeometry {
    fn clone(&self) -> Self {
        Self::default()
    }
}

/// What is kept is no part of what a context means.
impl PartialEq for PistonGeometry {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::context::Context;
    use crate::model::params::PumpModel;

    fn per_piston() -> Parameters {
        let mut p = Parameters::table_2_1();
        p.model.pump = PumpModel::Pistons;
        p
    }

    /// The pistons at (t, E) computed afresh, as the circuit did before it kept them.
    fn afresh(p: &Parameters, context: &Context, t: f64, e: f64) -> Vec<PistonAt> {
        let (s0, c0) = (p.pump.speed * t).rem_euclid(std::f64::consts::TAU).sin_cos();
        let pistons = &p.pistons;
        context
            .phases
            .iter()
            .map(|&(cp, sp)| {
                let (cos, sin) = (c0 * cp - s0 * sp, s0 * cp + c0 * sp);
                let (open_a, open_b) = pistons.openings(sin);
                let volume = pistons.chamber(p.pump.piston_area, p.carriage.e_max, e, 0.0, 0.0, (cos, sin)).0;
                let leak_conductance = context.leakage.leakage_partials(-e * cos, 1.0).d_dp;
                PistonAt { cos, sin, open_a, open_b, volume, leak_conductance }
            })
            .collect()
    }

    fn same_bits(a: &[PistonAt], b: &[PistonAt]) -> bool {
        let bits = |p: &PistonAt| [p.cos, p.sin, p.open_a, p.open_b, p.volume, p.leak_conductance].map(f64::to_bits);
        a.len() == b.len() && a.iter().zip(b).all(|(a, b)| bits(a) == bits(b))
    }

    #[test]
    fn the_kept_pistons_are_the_bits_computed_afresh() {
        let p = per_piston();
        let context = Context::new(&p);
        let kept = PistonGeometry::default();
        let e_max = p.carriage.e_max;
        // A stage's pattern: the same t at several E, the same E at a new t, and back.
        for (t, e) in [
            (1e-5, -0.95 * e_max),
            (1e-5, -0.9 * e_max),
            (1e-5, -0.9 * e_max),
            (2.5e-5, -0.9 * e_max),
            (1e-5, -0.95 * e_max),
        ] {
            let at = kept.at(&p, &context.phases, &context.leakage, t, e);
            assert!(same_bits(&at, &afresh(&p, &context, t, e)), "t {t:e}, E {e:e}");
        }
    }

    #[test]
    fn a_changed_parameter_is_never_served_from_the_kept_pistons() {
        let p = per_piston();
        let context = Context::new(&p);
        let kept = PistonGeometry::default();
        let (t, e) = (1e-4, -0.5 * p.carriage.e_max);
        drop(kept.at(&p, &context.phases, &context.leakage, t, e));
        // Every parameter the set follows from, changed alone at the same (t, E).
        let mut changed = Vec::new();
        for change in [
            (|q: &mut Parameters| q.pump.speed *= 1.1) as fn(&mut Parameters),
            |q| q.pistons.port_angle *= 0.9,
            |q| q.pistons.gap_angle *= 1.1,
            |q| q.pump.piston_area *= 1.1,
            |q| q.carriage.e_max *= 1.1,
            |q| q.pistons.dead_volume *= 1.1,
        ] {
            let mut q = p.clone();
            change(&mut q);
            changed.push((q, context.leakage.clone()));
        }
        let mut leakage = context.leakage.clone();
        leakage.clearance *= 1.1;
        changed.push((p.clone(), leakage));
        for (q, leakage) in changed {
            let fresh = Context { leakage, ..Context::new(&q) };
            let at = kept.at(&q, &fresh.phases, &fresh.leakage, t, e);
            assert!(!same_bits(&at, &afresh(&p, &context, t, e)), "the change moved nothing");
            assert!(same_bits(&at, &afresh(&q, &fresh, t, e)));
            drop(at);
            // And back: the original parameters' set again.
            let at = kept.at(&p, &context.phases, &context.leakage, t, e);
            assert!(same_bits(&at, &afresh(&p, &context, t, e)));
        }
    }
}
