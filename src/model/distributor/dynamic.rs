//! Passive distributor, dynamic form: the pressure-driven 6-way 3-position valve of the
//! thesis' SimHydraulics model (sections 2.3.3.3 and 2.6.3; equations (2.23)-(2.24),
//! (2.58)-(2.68); Figures 2.15-2.20). The ideal switch of the Simulink model is
//! `ideal.rs`. The derivations of the opening laws and of the defaults are in
//! docs/model.md.
//!
//! The position s = displacement/stroke lies in [-1, 1] (as `distributor::Connection::position`).
//! At s > 0 (E > 0, the pump delivers on side B): Rp -> pump A, pump B -> cylinder B,
//! cylinder A -> Ratm; at s < 0 the mirror image; at s = 0 all six orifices are closed
//! (Fig. 2.3). The angle is the thesis' with the opposite sign (its (2.24) reads
//! tau = D_pd*(p_pdA - p_pdB)), so that p_pump_b > p_pump_a drives s to +1.
//!
//! Motion, (2.23)-(2.24):
//!   I_pd*theta'' = D_pd*(p_B - p_A) - c*theta' + tau_stop     rotary butterfly, stops at +/-22.5 deg
//!   m*x''        = S*(p_B - p_A)    - c*x'     + F_stop       linear spool (Fig. 2.15(b))
//! The thesis neglects friction; the viscous damping c and the penalty stops ([`HardStop`])
//! are reconstructed. Moving, the butterfly takes in D_pd*theta' on side B and gives it back
//! on side A ([`PassiveDistributor::volume_rate`]): the pump flow that, in Fig. 2.20, "has
//! been used to move the passive distributor".
//!
//! Each orifice opens on one side of s = 0 only, with the normalised opening
//! u = (|s| - s0)/(1 - s0) clamped to [0, 1] (overlap s0, default 0), and passes A_full*phi(u):
//! - rectangular, (2.58) and (2.65): phi = u;
//! - circular, (2.59)-(2.64): phi = (theta - sin(theta))/pi with theta = 2*acos(1 - u)
//!   (reconstructed: the chord CD of the lens grows linearly from 0 to 2r over the stroke);
//! - triangular, (2.66)-(2.68): phi = u*(2 - u) (reconstructed: (2.66) as extracted is the
//!   ratio of the heights; the area ratio is its square, which (2.68) keeps).
//!
//! The clamp's ends are rounded over 1 % of the stroke ([`smooth_unit`], reconstructed), so
//! the openings are C1 where the butterfly meets its stops.
//!
//! Each path follows [`Fluid::orifice_flow`] ((2.10), (2.41)) with Table 2.1's discharge
//! coefficient 0.62; Ratm is at 0 Pa gauge. The two return paths meet the cylinder's vent
//! (2.41) after the return port, in series ([`series_gain`], reconstructed: the Simulink
//! model's ideal distributor joins the chamber not fed straight to the vent). The
//! distributor's gap leak (3.4) is in the pump circuit, between the two lines
//! (`circuit/detailed/distributor.rs`). With a cylinder pressure below p_Rp the butterfly is
//! pushed off its stop and throttles Rp down (2.6.3.1); nothing here prevents it
//! (`rp_above_the_working_pressure_pushes_the_distributor_off_its_stop`).
//!
//! Defaults, all reconstructed (Table 2.1 gives only the discharge coefficient): stroke
//! +/-22.5 deg (2.6.3.2); a rotary butterfly with circular orifices of 1e-5 m2 on all six
//! paths; D_pd = 0.75e-6 m3/rad, from the 20 ms switch of Fig. 2.20; I_pd = 1.2e-6 kg.m2;
//! c = 1.4e-4 N.m.s/rad; stops of 1e3 N.m/rad and 0.05 N.m.s/rad. The linear spool (8 mm)
//! moves in s exactly as the butterfly ([`Actuator::linear_equivalent`]).

use crate::model::coded::coded;
use crate::model::fluid::Fluid;
use crate::model::hard_stop::HardStop;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Rotary butterfly (the prototype, 2.6.3.2) or linear spool (2.6.3.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kind {
    Rotary,
    Linear,
}

/// Shape of the six orifices: how the normalised opening u in [0, 1] maps to the open
/// fraction phi(u) of the full area.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum OpeningLaw {
    Circular,
    Rectangular,
    Triangular,
}

coded!(OpeningLaw { 0 => Circular "circular", 1 => Rectangular "rectangular", 2 => Triangular "triangular" });

impl OpeningLaw {
    /// Open fraction phi(u) of the full area at the normalised opening `u`.
    #[inline]
    pub fn fraction(self, u: f64) -> f64 {
        self.fraction_partials(u).0
    }

    /// phi(u) and dphi/du; u is clamped to [0, 1], with a zero derivative where it is.
    #[inline]
    pub fn fraction_partials(self, u: f64) -> (f64, f64) {
        if u <= 0.0 {
            return (0.0, 0.0);
        }
        if u >= 1.0 {
            return (1.0, 0.0);
        }
        match self {
            OpeningLaw::Rectangular => (u, 1.0),
            OpeningLaw::Triangular => (u * (2.0 - u), 2.0 * (1.0 - u)),
            OpeningLaw::Circular => {
                let half = 2.0 * (0.5 * u).sqrt().asin(); // theta/2 = acos(1 - u), accurate at small u
                let theta = 2.0 * half;
                (theta_minus_sin(theta) / PI, 4.0 / PI * half.sin())
            }
        }
    }
}

/// Half-width of the rounding of the opening's ends (reconstructed, 1 % of the stroke).
pub const OPENING_ROUNDING: f64 = 0.01;

/// The normalised opening u clamped to [0, 1] with rounded ends, and its derivative: C1
/// where the plain clamp has kinks (at u = 0 and at the stroke, where the butterfly also
/// meets its stop; Newton's iterations stall on such a kink when it is crossed fast). It is
/// u in [e, 1 - e], 0 below -e, 1 above 1 + e, and parabolic in between (e =
/// [`OPENING_ROUNDING`]): the distributor is 99.75 % open at the stop, and passes 0.25 % of
/// the rectangular law's area when centred.
#[inline]
pub fn smooth_unit(u: f64) -> (f64, f64) {
    let e = OPENING_ROUNDING;
    if u <= -e {
        (0.0, 0.0)
    } else if u < e {
        ((u + e) * (u + e) / (4.0 * e), (u + e) / (2.0 * e))
    } else if u <= 1.0 - e {
        (u, 1.0)
    } else if u < 1.0 + e {
        let d = u - 1.0 + e;
        (u - d * d / (4.0 * e), 1.0 - d / (2.0 * e))
    } else {
        (1.0, 0.0)
    }
}

/// theta - sin(theta) without the cancellation of the direct form at small theta.
#[inline]
fn theta_minus_sin(theta: f64) -> f64 {
    if theta < 0.1 {
        let t2 = theta * theta;
        theta * t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0)))
    } else {
        theta - theta.sin()
    }
}

/// Time constant [s] of the storage-mode lock ([`PassiveDistributor::storage_lock_damping`]).
/// 1 us: with the default butterfly, 10 bar across the lines (intake at Ratm, delivery at
/// Rp) move it at D_pd*dp*t/I_pd = 0.63 rad/s instead of slamming it into the far stop at
/// 300 rad/s: it reaches that stop gently, in about a second. The stiff mode it adds (1e6 1/s)
/// is what the L-stable method takes in its stride; RK4 needs h < 2.8 us in storage then.
pub const STORAGE_LOCK_TIME: f64 = 1e-6;

/// The moving part: butterfly (rotary) or spool (linear). Units: rotary [kg.m2], [m3/rad],
/// [rad], [N.m.s/rad], stop in [N.m/rad] and [N.m.s/rad]; linear [kg], [m2], [m], [N.s/m],
/// stop in [N/m] and [N.s/m].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Actuator {
    /// Inertia I_pd (rotary) or mass (linear).
    pub inertia: f64,
    /// Displacement D_pd (rotary, (2.24)) or piston area (linear).
    pub displacement: f64,
    /// Stroke: the stops sit at +/-stroke, where the orifices are fully open.
    pub stroke: f64,
    /// Viscous damping (reconstructed).
    pub damping: f64,
    /// End stops at +/-stroke.
    pub stop: HardStop,
}

impl Actuator {
    /// The linear spool of piston area `area` that moves exactly like this butterfly in the
    /// normalised position s: x = lambda*theta with lambda = D_pd/area (same swept volume),
    /// mass I_pd/lambda^2, damping and stop coefficients divided by lambda^2.
    pub fn linear_equivalent(&self, area: f64) -> Self {
        let lambda = self.displacement / area;
        let l2 = lambda * lambda;
        Self {
            inertia: self.inertia / l2,
            displacement: area,
            stroke: self.stroke * lambda,
            damping: self.damping / l2,
            stop: HardStop {
                stiffness: self.stop.stiffness / l2,
                damping: self.stop.damping / l2,
                smoothing: self.stop.smoothing * lambda,
            },
        }
    }
}

/// One value per path of the 6-way valve (areas [m2], or their derivatives).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Openings {
    pub rp_to_pump_a: f64,
    pub rp_to_pump_b: f64,
    pub pump_a_to_cylinder_a: f64,
    pub pump_b_to_cylinder_b: f64,
    pub cylinder_a_to_atm: f64,
    pub cylinder_b_to_atm: f64,
}

impl Openings {
    /// The same value on all six paths.
    pub fn uniform(value: f64) -> Self {
        Self {
            rp_to_pump_a: value,
            rp_to_pump_b: value,
            pump_a_to_cylinder_a: value,
            pump_b_to_cylinder_b: value,
            cylinder_a_to_atm: value,
            cylinder_b_to_atm: value,
        }
    }

    /// The six values in the order of [`PATHS`].
    pub fn to_array(self) -> [f64; 6] {
        [
            self.rp_to_pump_a,
            self.rp_to_pump_b,
            self.pump_a_to_cylinder_a,
            self.pump_b_to_cylinder_b,
            self.cylinder_a_to_atm,
            self.cylinder_b_to_atm,
        ]
    }

    /// Scales each value of `self` by the open fraction of its side: `plus` for the paths
    /// open at s > 0, `minus` for those open at s < 0.
    fn sided(&self, plus: f64, minus: f64) -> Self {
        Self {
            rp_to_pump_a: self.rp_to_pump_a * plus,
            rp_to_pump_b: self.rp_to_pump_b * minus,
            pump_a_to_cylinder_a: self.pump_a_to_cylinder_a * minus,
            pump_b_to_cylinder_b: self.pump_b_to_cylinder_b * plus,
            cylinder_a_to_atm: self.cylinder_a_to_atm * plus,
            cylinder_b_to_atm: self.cylinder_b_to_atm * minus,
        }
    }
}

/// No orifice between the return port and Ratm ([`PassiveDistributor::flows`]).
pub const NO_OUTLET: f64 = f64::INFINITY;

/// Cd*A [m2] of an orifice of Cd*A `gain` in series with one of Cd*A `outlet`, and its
/// derivative with respect to `gain`. Through both the same flow Q drops dp1 + dp2, and with
/// the turbulent law dp = rho/2 (Q/(Cd A))^2 each: 1/(Cd A)^2 = 1/gain^2 + 1/outlet^2, exact
/// where both are turbulent; the regularised law of [`Fluid::orifice_flow`] at the combined
/// gain is the reconstructed transition near dp = 0. Closed (0) when either is.
#[inline]
pub fn series_gain(gain: f64, outlet: f64) -> (f64, f64) {
    if outlet == NO_OUTLET {
        return (gain, 1.0);
    }
    if gain == 0.0 || outlet == 0.0 {
        return (0.0, if outlet == 0.0 { 0.0 } else { 1.0 });
    }
    let r = outlet / (gain * gain + outlet * outlet).sqrt();
    (gain * r, r * r * r)
}

/// Hydraulic nodes the distributor connects, indices into [`DistributorFlows::to_array`]
/// and into the rows and columns of [`FlowPartials`].
pub mod node {
    pub const PUMP_A: usize = 0;
    pub const PUMP_B: usize = 1;
    pub const RP: usize = 2;
    pub const CYL_A: usize = 3;
    pub const CYL_B: usize = 4;
    /// The atmospheric reservoir: fixed at 0 Pa gauge, so it has a row but no column.
    pub const ATM: usize = 5;
}

/// (from, to) node of each path, in the order of [`Openings::to_array`]; a positive
/// pressure drop p_from - p_to drives a positive flow along it.
pub const PATHS: [(usize, usize); 6] = [
    (node::RP, node::PUMP_A),
    (node::RP, node::PUMP_B),
    (node::PUMP_A, node::CYL_A),
    (node::PUMP_B, node::CYL_B),
    (node::CYL_A, node::ATM),
    (node::CYL_B, node::ATM),
];

/// Net flows [m3/s] into each node through the six orifices; they sum to zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DistributorFlows {
    pub into_pump_a: f64,
    pub into_pump_b: f64,
    pub into_rp: f64,
    pub into_cylinder_a: f64,
    pub into_cylinder_b: f64,
    pub into_atm: f64,
}

impl DistributorFlows {
    fn from_array(q: [f64; 6]) -> Self {
        Self {
            into_pump_a: q[node::PUMP_A],
            into_pump_b: q[node::PUMP_B],
            into_rp: q[node::RP],
            into_cylinder_a: q[node::CYL_A],
            into_cylinder_b: q[node::CYL_B],
            into_atm: q[node::ATM],
        }
    }

    /// The six net flows in [`node`] order.
    pub fn to_array(self) -> [f64; 6] {
        [self.into_pump_a, self.into_pump_b, self.into_rp, self.into_cylinder_a, self.into_cylinder_b, self.into_atm]
    }
}

/// Derivatives of the net flows: `d_pressure[i][j]` = d(flow into node i)/d(p of node j)
/// [m3/(s.Pa)] for j in PUMP_A..=CYL_B (Ratm is fixed), `d_displacement[i]` = d(flow into
/// node i)/d(displacement) [m3/s per rad or per m].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowPartials {
    pub d_pressure: [[f64; 5]; 6],
    pub d_displacement: [f64; 6],
}

/// The acceleration of the butterfly/spool and its partial derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelerationPartials {
    pub acceleration: f64,
    pub d_displacement: f64,
    pub d_velocity: f64,
    pub d_p_pump_a: f64,
    pub d_p_pump_b: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PassiveDistributor {
    pub kind: Kind,
    pub opening_law: OpeningLaw,
    /// The rotary butterfly, used when `kind` is [`Kind::Rotary`].
    pub butterfly: Actuator,
    /// The linear spool, used when `kind` is [`Kind::Linear`].
    pub spool: Actuator,
    /// Area [m2] of each orifice when fully open (reconstructed, see the module doc).
    pub full_area: Openings,
    /// Discharge coefficient of the six orifices (Table 2.1's C = 0.62).
    pub discharge_coefficient: f64,
    /// Overlap s0 in [0, 1) (must stay below 1): fraction of the stroke on each side of s = 0
    /// over which all six orifices stay closed (reconstructed; the thesis' curves open from
    /// s = 0: default 0).
    pub overlap: f64,
}

/// Piston area of the linear spool, a bore of 8 mm (2.6.3.1).
pub const SPOOL_AREA: f64 = PI * 0.25 * 8e-3 * 8e-3;

impl PassiveDistributor {
    /// The prototype's rotary butterfly with circular orifices; every value is reconstructed
    /// (see the module doc), Table 2.1 only gives the discharge coefficient.
    pub fn table_2_1() -> Self {
        let butterfly = Actuator {
            inertia: 1.2e-6,
            displacement: 0.75e-6,
            stroke: 22.5_f64.to_radians(),
            damping: 1.4e-4,
            stop: HardStop { smoothing: 1e-4, ..HardStop::new(1e3, 0.05) },
        };
        let spool = butterfly.linear_equivalent(SPOOL_AREA);
        Self {
            kind: Kind::Rotary,
            opening_law: OpeningLaw::Circular,
            butterfly,
            spool,
            full_area: Openings::uniform(1e-5),
            discharge_coefficient: 0.62,
            overlap: 0.0,
        }
    }

    /// The moving part selected by `kind`.
    #[inline]
    pub fn actuator(&self) -> &Actuator {
        match self.kind {
            Kind::Rotary => &self.butterfly,
            Kind::Linear => &self.spool,
        }
    }

    /// Stroke [rad or m]: the displacement at which the orifices are fully open.
    #[inline]
    pub fn stroke(&self) -> f64 {
        self.actuator().stroke
    }

    /// Normalised position s = displacement/stroke, clamped to [-1, 1] (the displacement
    /// goes slightly beyond the stroke while the stops are compressed).
    #[inline]
    pub fn position(&self, displacement: f64) -> f64 {
        (displacement / self.stroke()).clamp(-1.0, 1.0)
    }

    /// Open fractions of the two sides and their derivatives with respect to the
    /// displacement: (phi_plus, dphi_plus/dx, phi_minus, dphi_minus/dx).
    #[inline]
    fn side_fractions(&self, displacement: f64) -> (f64, f64, f64, f64) {
        let s = displacement / self.stroke();
        let du_dx = 1.0 / ((1.0 - self.overlap) * self.stroke());
        let side = |u: f64| {
            let (u, du) = smooth_unit(u);
            let (phi, dphi) = self.opening_law.fraction_partials(u);
            (phi, dphi * du)
        };
        let (plus, d_plus) = side((s - self.overlap) / (1.0 - self.overlap));
        let (minus, d_minus) = side((-s - self.overlap) / (1.0 - self.overlap));
        (plus, d_plus * du_dx, minus, -d_minus * du_dx)
    }

    /// The six open areas [m2] at `displacement` [rad or m].
    #[inline]
    pub fn openings(&self, displacement: f64) -> Openings {
        let (plus, _, minus, _) = self.side_fractions(displacement);
        self.full_area.sided(plus, minus)
    }

    /// The six open areas and their derivatives with respect to the displacement [m2/rad or m]
    /// (continuous: the ends of the opening are rounded, [`smooth_unit`]).
    #[inline]
    pub fn openings_partials(&self, displacement: f64) -> (Openings, Openings) {
        let (plus, d_plus, minus, d_minus) = self.side_fractions(displacement);
        (self.full_area.sided(plus, minus), self.full_area.sided(d_plus, d_minus))
    }

    /// Angular or linear acceleration of the butterfly/spool [rad/s2 or m/s2].
    #[inline]
    pub fn acceleration(&self, displacement: f64, velocity: f64, p_pump_a: f64, p_pump_b: f64) -> f64 {
        let a = self.actuator();
        let drive = a.displacement * (p_pump_b - p_pump_a) - a.damping * velocity;
        (drive + a.stop.force(displacement, velocity, -a.stroke, a.stroke)) / a.inertia
    }

    /// Viscous damping [N.m.s/rad or N.s/m] that holds the butterfly/spool in storage mode
    /// (reconstructed, see `circuit/detailed/mod.rs`, "Storage"): the active distributor shuts the
    /// orifices' far side and the oil trapped behind them can only creep past the vane, so
    /// the motion decays with the time constant [`STORAGE_LOCK_TIME`]. Added to the normal
    /// damping; the line pressures still act on it, so it creeps at D*dp/c_lock.
    #[inline]
    pub fn storage_lock_damping(&self) -> f64 {
        self.actuator().inertia / STORAGE_LOCK_TIME
    }

    /// [`PassiveDistributor::acceleration`] with its partial derivatives.
    #[inline]
    pub fn acceleration_partials(
        &self,
        displacement: f64,
        velocity: f64,
        p_pump_a: f64,
        p_pump_b: f64,
    ) -> AccelerationPartials {
        let a = self.actuator();
        let (_, stop_dx, stop_dv) = a.stop.force_partials(displacement, velocity, -a.stroke, a.stroke);
        AccelerationPartials {
            acceleration: self.acceleration(displacement, velocity, p_pump_a, p_pump_b),
            d_displacement: stop_dx / a.inertia,
            d_velocity: (stop_dv - a.damping) / a.inertia,
            d_p_pump_a: -a.displacement / a.inertia,
            d_p_pump_b: a.displacement / a.inertia,
        }
    }

    /// Rates [m3/s] at which the volumes of pump sides A and B grow as the butterfly/spool
    /// moves at `velocity`: (-D*v, +D*v), D = D_pd or the spool area. Moving towards s = +1
    /// (pushed by p_pump_b) takes oil in on side B and gives it back on side A. The side
    /// volumes are V0 - D*x and V0 + D*x, and these rates are the dV/dt of
    /// [`Fluid::pressure_rate`] for the two pump lines.
    #[inline]
    pub fn volume_rate(&self, velocity: f64) -> (f64, f64) {
        let d = self.actuator().displacement;
        (-d * velocity, d * velocity)
    }

    /// Net flows into the five nodes and Ratm through the six orifices, for the gauge
    /// pressures [Pa] of pump side A, pump side B, Rp and the cylinder chambers (Ratm at 0).
    /// `outlet` is Cd*A [m2] of the orifice between the return port and Ratm, in series with
    /// the two return orifices (the cylinder's vent; [`NO_OUTLET`] for none): see
    /// [`series_gain`].
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn flows(
        &self,
        fluid: &Fluid,
        displacement: f64,
        p_pump_a: f64,
        p_pump_b: f64,
        p_rp: f64,
        p_cyl_a: f64,
        p_cyl_b: f64,
        outlet: f64,
    ) -> DistributorFlows {
        let p = [p_pump_a, p_pump_b, p_rp, p_cyl_a, p_cyl_b, 0.0];
        let areas = self.openings(displacement).to_array();
        let mut into = [0.0; 6];
        for (&(from, to), area) in PATHS.iter().zip(areas) {
            let dp = p[from] - p[to];
            let q = if to == node::ATM && outlet != NO_OUTLET {
                fluid.orifice_flow(1.0, series_gain(self.discharge_coefficient * area, outlet).0, dp)
            } else {
                fluid.orifice_flow(self.discharge_coefficient, area, dp)
            };
            into[from] -= q;
            into[to] += q;
        }
        DistributorFlows::from_array(into)
    }

    /// [`PassiveDistributor::flows`] with the derivatives of every net flow.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn flows_partials(
        &self,
        fluid: &Fluid,
        displacement: f64,
        p_pump_a: f64,
        p_pump_b: f64,
        p_rp: f64,
        p_cyl_a: f64,
        p_cyl_b: f64,
        outlet: f64,
    ) -> (DistributorFlows, FlowPartials) {
        let p = [p_pump_a, p_pump_b, p_rp, p_cyl_a, p_cyl_b, 0.0];
        let (areas, d_areas) = self.openings_partials(displacement);
        let mut into = [0.0; 6];
        let mut partials = FlowPartials { d_pressure: [[0.0; 5]; 6], d_displacement: [0.0; 6] };
        for ((&(from, to), area), d_area) in PATHS.iter().zip(areas.to_array()).zip(d_areas.to_array()) {
            let dp = p[from] - p[to];
            let (o, d_gain) = if to == node::ATM && outlet != NO_OUTLET {
                let (gain, d_gain) = series_gain(self.discharge_coefficient * area, outlet);
                (fluid.orifice_flow_partials(1.0, gain, dp), d_gain * self.discharge_coefficient)
            } else {
                (fluid.orifice_flow_partials(self.discharge_coefficient, area, dp), 1.0)
            };
            into[from] -= o.flow;
            into[to] += o.flow;
            let dq_dx = o.d_area * d_gain * d_area;
            partials.d_displacement[from] -= dq_dx;
            partials.d_displacement[to] += dq_dx;
            for (row, sign) in [(from, -1.0), (to, 1.0)] {
                // d(flow into row)/dp_from = sign*dq/d(dp), d/dp_to = -sign*dq/d(dp).
                if from != node::ATM {
                    partials.d_pressure[row][from] += sign * o.d_dp;
                }
                if to != node::ATM {
                    partials.d_pressure[row][to] -= sign * o.d_dp;
                }
            }
        }
        (DistributorFlows::from_array(into), partials)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::{OdeSystem, Rk4};

    /// Cd*A of the cylinder's default vent (1 mm, Cd 0.62).
    const VENT: f64 = 0.62 * PI * 1e-6;

    #[test]
    fn two_orifices_in_series_share_the_drop_by_the_orifice_law() {
        // The flow through the series gain drops rho/2 (Q/gain)^2 in each orifice; the drops
        // add up to the whole (the turbulent law, dp >> pt: the laminar transition's share is
        // (pt/dp)^2/4, under 3e-5 here).
        let fluid = Fluid::table_2_1();
        for (gain, outlet, dp) in [(0.62e-5, VENT, 2e5), (VENT, 0.62e-5, 5e5), (1e-7, 1e-5, 1e6), (3e-6, 3e-6, 1e5)] {
            let (series, slope) = series_gain(gain, outlet);
            let q = fluid.orifice_flow(1.0, series, dp);
            let drop = |k: f64| 0.5 * fluid.density * (q / k).powi(2);
            assert!(((drop(gain) + drop(outlet)) / dp - 1.0).abs() < 1e-4, "{gain:e} {outlet:e}");
            // The derivative with respect to the first gain, against central differences.
            let h = 1e-6 * gain;
            let fd = (series_gain(gain + h, outlet).0 - series_gain(gain - h, outlet).0) / (2.0 * h);
            assert!((slope / fd - 1.0).abs() < 1e-6, "{slope} vs {fd}");
        }
        // Closed when either is; nothing after the port leaves the orifice alone.
        assert_eq!(series_gain(0.0, VENT).0, 0.0);
        assert_eq!(series_gain(1e-6, 0.0), (0.0, 0.0));
        assert_eq!(series_gain(1e-6, NO_OUTLET), (1e-6, 1.0));
    }

    const LAWS: [OpeningLaw; 3] = [OpeningLaw::Circular, OpeningLaw::Rectangular, OpeningLaw::Triangular];

    fn close(a: f64, b: f64, rel: f64, abs: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
    }

    /// Deterministic pseudo-random numbers in [0, 1) (no dependency for a test).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next()
        }
    }

    #[test]
    fn opening_laws_run_from_closed_to_full_monotonically_and_continuously() {
        for law in LAWS {
            assert_eq!(law.fraction(0.0), 0.0);
            assert_eq!(law.fraction(-0.3), 0.0);
            assert!((law.fraction(1.0) - 1.0).abs() < 1e-15);
            assert_eq!(law.fraction(1.7), 1.0);
            let n = 10_000;
            let mut last = 0.0;
            for i in 1..=n {
                let u = i as f64 / n as f64;
                let phi = law.fraction(u);
                assert!(phi > last, "{law:?} not increasing at u = {u}");
                // Continuity: no step larger than the steepest slope allows (4/pi, 1, 2).
                assert!(phi - last <= 2.0 / n as f64 + 1e-12, "{law:?} jumps at u = {u}");
                last = phi;
            }
            // Continuous at both ends of the open range.
            assert!(law.fraction(1e-12) < 1e-11);
            assert!((law.fraction(1.0 - 1e-12) - 1.0).abs() < 1e-11);
        }
        assert_eq!(OpeningLaw::Rectangular.fraction(0.3), 0.3);
    }

    #[test]
    fn circular_law_is_the_lens_of_two_equal_circles() {
        // (2.59)-(2.64) against the textbook lens of two circles of radius r whose centres are
        // d = 2r(1 - u) apart, and against a direct quadrature of the intersection.
        let r = 1.7e-3;
        for u in [0.01, 0.1, 0.25, 0.5, 0.8, 0.97] {
            let d: f64 = 2.0 * r * (1.0 - u);
            let lens = 2.0 * r * r * (d / (2.0 * r)).acos() - 0.5 * d * (4.0 * r * r - d * d).sqrt();
            let phi = OpeningLaw::Circular.fraction(u);
            assert!(close(phi * PI * r * r, lens, 1e-12, 0.0), "u = {u}: {} vs {lens}", phi * PI * r * r);
            // Midpoint quadrature over x of the overlap of the two vertical chords.
            let n = 200_000;
            let (x0, x1) = (d - r, r);
            let dx = (x1 - x0) / n as f64;
            let area: f64 = (0..n)
                .map(|i| {
                    let x = x0 + (i as f64 + 0.5) * dx;
                    let half = (r * r - x * x).min(r * r - (x - d) * (x - d));
                    2.0 * half.max(0.0).sqrt() * dx
                })
                .sum();
            assert!(close(area, lens, 1e-6, 0.0), "u = {u}: quadrature {area} vs {lens}");
            // The lens grows by its chord AB times the speed 2r at which the centres close in.
            let chord = 2.0 * (r * r - 0.25 * d * d).sqrt();
            let (_, dphi) = OpeningLaw::Circular.fraction_partials(u);
            assert!(close(dphi * PI * r * r, 2.0 * r * chord, 1e-12, 0.0));
            // (2.60) with DH = CD/2 = r*u.
            let theta = 2.0 * ((r - r * u) / r).acos();
            assert!(close(phi, (theta - theta.sin()) / PI, 1e-9, 1e-15));
        }
        // The small-angle series and the direct form agree where they meet (theta = 0.1).
        let u_joint = 2.0 * (0.025_f64).sin().powi(2);
        let below = OpeningLaw::Circular.fraction(u_joint * (1.0 - 1e-12));
        let above = OpeningLaw::Circular.fraction(u_joint * (1.0 + 1e-12));
        assert!(close(below, above, 1e-10, 0.0), "{below} vs {above}");
        // Slow near zero: phi ~ (8/3/pi)*sqrt(2)*u^1.5 (theta^3/6 with theta = 2*sqrt(2u)).
        let u = 1e-6;
        assert!(close(OpeningLaw::Circular.fraction(u), 8.0 * 2f64.sqrt() / (3.0 * PI) * u.powf(1.5), 1e-5, 0.0));
    }

    #[test]
    fn triangular_law_is_the_uncovered_trapezoid() {
        // Triangle ABC, base BC = b, height AH = H; uncovered from the base up to h the open
        // section BCDE is a trapezoid whose top DE = b*(H - h)/H (similar triangles).
        let (b, height) = (2.0e-3, 3.0e-3);
        for u in [0.05, 0.2, 0.5, 0.75, 0.99] {
            let h = u * height;
            let de = b * (height - h) / height;
            let trapezoid = 0.5 * (b + de) * h;
            let abc = 0.5 * b * height;
            assert!(close(OpeningLaw::Triangular.fraction(u), trapezoid / abc, 1e-13, 0.0));
        }
        // Flat at the end of the stroke, twice the rectangular slope at zero.
        assert!(OpeningLaw::Triangular.fraction_partials(1.0 - 1e-9).1 < 1e-8);
        assert!(close(OpeningLaw::Triangular.fraction_partials(1e-9).1, 2.0, 1e-8, 0.0));
    }

    #[test]
    fn each_side_opens_its_three_paths_and_the_openings_are_continuous() {
        for law in LAWS {
            for overlap in [0.0, 0.15] {
                let d = PassiveDistributor { opening_law: law, overlap, ..PassiveDistributor::table_2_1() };
                let st = d.stroke();
                let full = d.full_area.rp_to_pump_a;
                // Closed at s = 0, but for the rounding of the opening's ends (`smooth_unit`)
                // when there is no overlap.
                let o = d.openings(0.0);
                let rounding = if overlap > 0.0 { 0.0 } else { law.fraction(OPENING_ROUNDING / 4.0) * full };
                assert!(o.to_array().iter().all(|&a| a <= rounding), "closed at s = 0");
                let plus = d.openings(0.6 * st);
                assert!(plus.rp_to_pump_a > 0.0 && plus.pump_b_to_cylinder_b > 0.0 && plus.cylinder_a_to_atm > 0.0);
                assert!(plus.rp_to_pump_b == 0.0 && plus.pump_a_to_cylinder_a == 0.0 && plus.cylinder_b_to_atm == 0.0);
                let minus = d.openings(-0.6 * st);
                assert_eq!(minus.rp_to_pump_b, plus.rp_to_pump_a);
                assert_eq!(minus.pump_a_to_cylinder_a, plus.pump_b_to_cylinder_b);
                assert_eq!(minus.cylinder_b_to_atm, plus.cylinder_a_to_atm);
                assert!(d.openings(st).rp_to_pump_a > 0.99 * full);
                assert_eq!(d.openings((1.0 + 1.5 * OPENING_ROUNDING) * st).pump_b_to_cylinder_b, full);
                // Inside the overlap everything stays shut.
                if overlap > 0.0 {
                    assert!(d.openings(0.9 * overlap * st).to_array().iter().all(|&a| a == 0.0));
                }
                // Continuity in the displacement across 0, the overlap edges and the stroke.
                for x in [0.0, overlap * st, -overlap * st, st, -st] {
                    let (a, b) = (d.openings(x - 1e-10 * st), d.openings(x + 1e-10 * st));
                    for (p, q) in a.to_array().iter().zip(b.to_array()) {
                        assert!((p - q).abs() < 1e-8 * full, "{law:?} jumps at x = {x}");
                    }
                }
                assert_eq!(d.position(2.0 * st), 1.0);
                assert_eq!(d.position(-0.5 * st), -0.5);
            }
        }
    }

    #[test]
    fn opening_partials_match_central_differences_on_every_branch() {
        for law in LAWS {
            for overlap in [0.0, 0.1] {
                let d = PassiveDistributor { opening_law: law, overlap, ..PassiveDistributor::table_2_1() };
                let st = d.stroke();
                // Closed (one side), inside the overlap, opening, nearly saturated, in the stops.
                for s in [-1.05, -0.97, -0.6, -0.3, -0.05, 0.05, 0.12, 0.4, 0.8, 0.995, 1.02] {
                    let x = s * st;
                    let (areas, slopes) = d.openings_partials(x);
                    assert_eq!(areas, d.openings(x));
                    let h = 1e-7 * st;
                    let (ap, am) = (d.openings(x + h).to_array(), d.openings(x - h).to_array());
                    for (k, slope) in slopes.to_array().iter().enumerate() {
                        let fd = (ap[k] - am[k]) / (2.0 * h);
                        assert!(
                            close(*slope, fd, 1e-5, 1e-9 * d.full_area.rp_to_pump_a / st),
                            "{law:?} s={s} path {k}: {slope} vs {fd}"
                        );
                    }
                    if s.abs() > 1.0 {
                        assert!(slopes.to_array().iter().all(|&v| v == 0.0), "saturated in the stops");
                    }
                }
            }
        }
    }

    fn pressures(rng: &mut Lcg) -> [f64; 5] {
        // Pump sides, Rp, cylinder chambers: from a little below 0 (suction) to 60 bar, with
        // some drops inside the laminar band of the orifice law.
        let mut p = [0.0; 5];
        for v in p.iter_mut() {
            *v = match (rng.next() * 3.0) as u32 {
                0 => rng.range(-0.3e5, 0.3e5),
                1 => rng.range(-2e3, 2e3),
                _ => rng.range(0.0, 60e5),
            };
        }
        p
    }

    #[test]
    fn flows_conserve_volume_for_arbitrary_pressures_and_positions() {
        let fluid = Fluid::table_2_1();
        let mut rng = Lcg(7);
        for law in LAWS {
            let d = PassiveDistributor { opening_law: law, ..PassiveDistributor::table_2_1() };
            for (k, _) in (0..2000).enumerate() {
                let x = rng.range(-1.1, 1.1) * d.stroke();
                let p = pressures(&mut rng);
                // Every other draw with a vent of 1 mm after the return port.
                let outlet = if k % 2 == 0 { NO_OUTLET } else { VENT };
                let q = d.flows(&fluid, x, p[0], p[1], p[2], p[3], p[4], outlet).to_array();
                let scale = q.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                assert!(q.iter().sum::<f64>().abs() <= 1e-14 * scale + 1e-30, "{q:?}");
            }
        }
    }

    #[test]
    fn flows_follow_the_orifice_law_on_the_open_paths() {
        let fluid = Fluid::table_2_1();
        let d = PassiveDistributor::table_2_1();
        let x = 0.7 * d.stroke();
        let (pa, pb, prp, pca, pcb) = (-0.2e5, 3e5, 0.5e5, 1.5e5, 2.5e5);
        let o = d.openings(x);
        let q = |a: f64, dp: f64| fluid.orifice_flow(0.62, a, dp);
        let f = d.flows(&fluid, x, pa, pb, prp, pca, pcb, NO_OUTLET);
        assert_eq!(f.into_pump_a, q(o.rp_to_pump_a, prp - pa));
        assert_eq!(f.into_pump_b, -q(o.pump_b_to_cylinder_b, pb - pcb));
        assert_eq!(f.into_rp, -q(o.rp_to_pump_a, prp - pa));
        assert_eq!(f.into_cylinder_a, -q(o.cylinder_a_to_atm, pca));
        assert_eq!(f.into_cylinder_b, q(o.pump_b_to_cylinder_b, pb - pcb));
        assert_eq!(f.into_atm, q(o.cylinder_a_to_atm, pca));
    }

    #[test]
    fn flow_partials_match_central_differences_on_every_branch() {
        let fluid = Fluid::table_2_1();
        let mut rng = Lcg(11);
        for law in LAWS {
            for overlap in [0.0, 0.1] {
                let d = PassiveDistributor { opening_law: law, overlap, ..PassiveDistributor::table_2_1() };
                let st = d.stroke();
                for (s, outlet) in [-1.03, -0.99, -0.5, -0.05, 0.0, 0.06, 0.3, 0.9, 1.0, 1.04]
                    .into_iter()
                    .flat_map(|s| [(s, NO_OUTLET), (s, VENT)])
                {
                    for _ in 0..20 {
                        let x = s * st;
                        let p = pressures(&mut rng);
                        let flows =
                            |x: f64, p: &[f64; 5]| d.flows(&fluid, x, p[0], p[1], p[2], p[3], p[4], outlet).to_array();
                        let (f, dq) = d.flows_partials(&fluid, x, p[0], p[1], p[2], p[3], p[4], outlet);
                        assert_eq!(f.to_array(), flows(x, &p));
                        for j in 0..5 {
                            // Well below the laminar scale pt (truncation), well above rounding.
                            let h = 1e-4 * fluid.transition_pressure;
                            let (mut pp, mut pm) = (p, p);
                            pp[j] += h;
                            pm[j] -= h;
                            let (fp, fm) = (flows(x, &pp), flows(x, &pm));
                            for i in 0..6 {
                                let fd = (fp[i] - fm[i]) / (2.0 * h);
                                let tol = 1e-6 * fd.abs() + 1e-22;
                                assert!(
                                    (dq.d_pressure[i][j] - fd).abs() <= tol,
                                    "{law:?} s={s} d{i}/dp{j}: {} vs {fd}",
                                    dq.d_pressure[i][j]
                                );
                            }
                        }
                        {
                            // The rounded ends make the openings C1: central differences
                            // everywhere, at s = 0 and at the stroke too.
                            let h = 1e-7 * st;
                            let (fp, fm) = (flows(x + h, &p), flows(x - h, &p));
                            for i in 0..6 {
                                let fd = (fp[i] - fm[i]) / (2.0 * h);
                                let tol = 1e-5 * fd.abs()
                                    + 1e-12 * f.to_array().iter().fold(0.0_f64, |m, v| m.max(v.abs())) / st;
                                assert!(
                                    (dq.d_displacement[i] - fd).abs() <= tol + 1e-20,
                                    "{law:?} s={s} d{i}/dx: {} vs {fd}",
                                    dq.d_displacement[i]
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn torque_balance_of_2_23_2_24_in_the_free_range_and_the_stops() {
        let d = PassiveDistributor::table_2_1();
        let b = &d.butterfly;
        let (pa, pb) = (1e5, 1.5e5);
        // Free range: I_pd*theta'' = D_pd*(p_B - p_A) - c*theta'.
        let a = d.acceleration(0.1, 2.0, pa, pb);
        assert!(close(a * b.inertia, b.displacement * (pb - pa) - b.damping * 2.0, 1e-14, 0.0));
        // Pressed 1 mrad into the upper stop while still moving in: the stop adds -k*delta - c_s*v.
        let x = b.stroke + 1e-3;
        let a = d.acceleration(x, 0.5, pa, pb);
        // (Beyond the contact's smoothing depth s the spring is k*(delta - s/2), `hard_stop.rs`.)
        let spring = b.stop.stiffness * (1e-3 - 0.5 * b.stop.smoothing);
        let expected = b.displacement * (pb - pa) - b.damping * 0.5 - spring - b.stop.damping * 0.5;
        assert!(close(a * b.inertia, expected, 1e-12, 0.0));
        // Leaving the stop fast: it never pulls.
        let a = d.acceleration(x, -100.0, pa, pb);
        assert!(close(a * b.inertia, b.displacement * (pb - pa) + b.damping * 100.0, 1e-12, 0.0));
        // Lower stop, mirror image.
        let a = d.acceleration(-x, -0.5, pb, pa);
        assert!(close(a * b.inertia, -expected, 1e-12, 0.0));
        // At rest in the stop, balance where D*dp = k*delta.
        let (plain, smoothing) = (b.displacement * (pb - pa) / b.stop.stiffness, b.stop.smoothing);
        // k*(delta - s/2) beyond the smoothing depth s, k*delta^2/(2*s) within it.
        let delta = if plain >= 0.5 * smoothing { plain + 0.5 * smoothing } else { (2.0 * smoothing * plain).sqrt() };
        assert!(d.acceleration(b.stroke + delta, 0.0, pa, pb).abs() < 1e-6);
    }

    #[test]
    fn acceleration_partials_match_central_differences() {
        for kind in [Kind::Rotary, Kind::Linear] {
            let d = PassiveDistributor { kind, ..PassiveDistributor::table_2_1() };
            let st = d.stroke();
            let vs = st / 0.02; // a stroke in 20 ms
            // Free, in each stop moving in, in each stop leaving slowly, leaving fast (no force).
            for (s, v) in [(0.3, 0.5), (1.003, 0.2), (1.003, -0.01), (1.003, -50.0), (-1.003, -0.2), (-1.003, 0.01)] {
                let (x, v) = (s * st, v * vs);
                let (pa, pb) = (0.8e5, 1.1e5);
                let ap = d.acceleration_partials(x, v, pa, pb);
                assert_eq!(ap.acceleration, d.acceleration(x, v, pa, pb));
                let fd = |f: &dyn Fn(f64) -> f64, z: f64, h: f64| (f(z + h) - f(z - h)) / (2.0 * h);
                let gx = fd(&|z| d.acceleration(z, v, pa, pb), x, 1e-9 * st);
                let gv = fd(&|z| d.acceleration(x, z, pa, pb), v, 1e-7 * vs);
                let ga = fd(&|z| d.acceleration(x, v, z, pb), pa, 1.0);
                let gb = fd(&|z| d.acceleration(x, v, pa, z), pb, 1.0);
                let scale = ap.acceleration.abs().max(1.0);
                assert!(
                    close(ap.d_displacement, gx, 1e-6, 1e-6 * scale / st),
                    "{kind:?} s={s}: {} vs {gx}",
                    ap.d_displacement
                );
                assert!(close(ap.d_velocity, gv, 1e-6, 1e-9 * scale / vs), "{kind:?} s={s}: {} vs {gv}", ap.d_velocity);
                assert!(close(ap.d_p_pump_a, ga, 1e-6, 0.0));
                assert!(close(ap.d_p_pump_b, gb, 1e-6, 0.0));
            }
        }
    }

    #[test]
    fn swept_volumes_carry_the_work_of_the_pressures() {
        // The torque's power D*(p_B - p_A)*theta' is the work p_A*dV_A + p_B*dV_B done by the oil.
        for kind in [Kind::Rotary, Kind::Linear] {
            let d = PassiveDistributor { kind, ..PassiveDistributor::table_2_1() };
            let a = d.actuator();
            let (pa, pb, v) = (2e5, 7e5, 3.0 * a.stroke);
            let (dva, dvb) = d.volume_rate(v);
            let power = a.displacement * (pb - pa) * v;
            assert!(close(pa * dva + pb * dvb, power, 1e-14, 0.0));
            assert_eq!(dva, -dvb);
            assert!(dvb > 0.0, "moving to +1 takes oil in on side B");
        }
    }

    #[test]
    fn linear_spool_moves_like_the_butterfly() {
        // (2.6.3.1): the linear model has "the same characteristics as the rotary distributor".
        let rotary = PassiveDistributor::table_2_1();
        let linear = PassiveDistributor { kind: Kind::Linear, ..rotary.clone() };
        let lambda = linear.stroke() / rotary.stroke();
        assert!(close(lambda, rotary.butterfly.displacement / linear.spool.displacement, 1e-14, 0.0));
        for (s, w) in [(0.2, 3.0), (0.9, -1.0), (1.002, 4.0), (-1.004, -2.0)] {
            let theta = s * rotary.stroke();
            let ar = rotary.acceleration(theta, w, 1e5, 1.3e5);
            let al = linear.acceleration(lambda * theta, lambda * w, 1e5, 1.3e5);
            assert!(close(al, lambda * ar, 1e-12, 0.0), "s={s}: {al} vs {}", lambda * ar);
            assert_eq!(linear.openings(lambda * theta), rotary.openings(theta));
            let (vr, vl) = (rotary.volume_rate(w), linear.volume_rate(lambda * w));
            assert!(close(vr.1, vl.1, 1e-14, 0.0));
        }
    }

    #[test]
    fn higher_pressure_on_pump_side_b_feeds_cylinder_b_and_vents_a() {
        // E > 0: the pump delivers on side B. The torque turns s towards +1, which opens
        // pump B -> cylinder B, cylinder A -> Ratm and Rp -> pump A.
        let fluid = Fluid::table_2_1();
        let d = PassiveDistributor::table_2_1();
        assert!(d.acceleration(0.0, 0.0, 0.0, 0.5e5) > 0.0);
        assert!(d.acceleration(0.0, 0.0, 0.5e5, 0.0) < 0.0);
        let (p_a, p_b, p_cyl) = (-0.05e5, 0.5e5, 0.3e5);
        let f = d.flows(&fluid, d.stroke(), p_a, p_b, 0.0, p_cyl, p_cyl, NO_OUTLET);
        assert!(f.into_cylinder_b > 0.0 && f.into_pump_b < 0.0, "pump B feeds cylinder B");
        assert!(f.into_cylinder_a < 0.0 && f.into_atm > 0.0, "cylinder A vents to Ratm");
        assert!(f.into_pump_a > 0.0 && f.into_rp < 0.0, "Rp refills pump side A");
        // And the mirror image for E < 0.
        let f = d.flows(&fluid, -d.stroke(), p_b, p_a, 0.0, p_cyl, p_cyl, NO_OUTLET);
        assert!(f.into_cylinder_a > 0.0 && f.into_cylinder_b < 0.0 && f.into_pump_b > 0.0);
        // Connection::position convention: -1 feeds A.
        assert_eq!(super::super::ideal::Connection::FeedB.position(), d.position(2.0 * d.stroke()));
    }

    #[test]
    fn full_opening_passes_the_pump_flow_with_a_small_drop() {
        // Far above the laminar band the orifice law inverts to dp = rho/2*(Q/(Cd*A))^2.
        let fluid = Fluid::table_2_1();
        let d = PassiveDistributor::table_2_1();
        let q_max = 2.0 * 20.0 * 0.197e-4 * 0.05e-2 * 50.0; // (2.9) at Emax, Table 2.1
        let a = d.openings(d.stroke());
        let drop = |q: f64, area: f64| 0.5 * fluid.density * (q / (d.discharge_coefficient * area)).powi(2);
        assert!(drop(q_max, a.pump_b_to_cylinder_b) < 0.05e5);
        assert!(drop(q_max, a.rp_to_pump_a) < 0.05e5);
        // The return of chamber B (fed A) carries ScylB/ScylA times the pump flow.
        assert!(drop(q_max * 9.6211 / 4.7124, d.openings(-d.stroke()).cylinder_b_to_atm) < 0.2e5);
        // And the law gives that flow at that drop.
        let dp = drop(q_max, a.pump_b_to_cylinder_b);
        assert!(close(fluid.orifice_flow(0.62, a.pump_b_to_cylinder_b, dp), q_max, 2e-2, 0.0));
    }

    #[test]
    fn step_pressure_moves_the_butterfly_from_closed_to_the_stop_in_about_20_ms() {
        // The pressure the pump builds while it drives the butterfly at Q/D_pd against its
        // damping: dp = c*Q/D_pd^2 (about 0.05 bar). Integrate (2.23)-(2.24) by explicit Euler
        // and compare with the closed form theta = w*(t - tau*(1 - exp(-t/tau))), w = D*dp/c,
        // tau = I/c, valid until the stop.
        let d = PassiveDistributor::table_2_1();
        let b = &d.butterfly;
        let q = 18.7e-6;
        let dp = b.damping * q / (b.displacement * b.displacement);
        let (w, tau) = (b.displacement * dp / b.damping, b.inertia / b.damping);
        let (mut x, mut v, h) = (0.0, 0.0, 1e-7);
        let mut steps = 0_u32;
        while x < b.stroke {
            let a = d.acceleration(x, v, 0.0, dp);
            x += h * v;
            v += h * a;
            steps += 1;
            if steps.is_multiple_of(10_000) {
                let t = steps as f64 * h;
                let exact = w * (t - tau * (1.0 - (-t / tau).exp()));
                assert!(close(x, exact, 1e-4, 1e-6), "t = {t}: {x} vs {exact}");
            }
        }
        let t = steps as f64 * h;
        println!("step of {dp:.0} Pa: closed to the stop in {:.1} ms", t * 1e3);
        assert!((0.015..0.030).contains(&t), "switching time {t} s");
        // A tenfold pressure switches much faster (inertia, then damping, limit it).
        let (mut x, mut v, mut t2) = (0.0, 0.0, 0.0);
        while x < b.stroke {
            let a = d.acceleration(x, v, 0.0, 10.0 * dp);
            x += h * v;
            v += h * a;
            t2 += h;
        }
        assert!(t2 < 0.4 * t, "{t2} vs {t}");
    }

    /// Pump lines A and B (volume `line_volume` each) between an ideal flow source (the
    /// averaged pump (2.9), ramped in 1 ms, delivering from A to B) and the distributor; Rp
    /// and the cylinder chambers at fixed pressures. States: displacement, velocity, p_A, p_B.
    struct PumpLines<'a> {
        distributor: &'a PassiveDistributor,
        fluid: Fluid,
        pump_flow: f64,
        line_volume: f64,
        p_rp: f64,
        p_cyl: f64,
    }

    impl PumpLines<'_> {
        fn pump_flow(&self, t: f64) -> f64 {
            self.pump_flow * (t / 1e-3).min(1.0)
        }
        fn flows(&self, x: &[f64]) -> DistributorFlows {
            self.distributor.flows(&self.fluid, x[0], x[2], x[3], self.p_rp, self.p_cyl, self.p_cyl, NO_OUTLET)
        }
    }

    impl OdeSystem for PumpLines<'_> {
        fn dimension(&self) -> usize {
            4
        }
        fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
            let q = self.pump_flow(t);
            let f = self.flows(x);
            let (dva, dvb) = self.distributor.volume_rate(x[1]);
            dx[0] = x[1];
            dx[1] = self.distributor.acceleration(x[0], x[1], x[2], x[3]);
            dx[2] = self.fluid.pressure_rate(self.line_volume, f.into_pump_a - q, dva);
            dx[3] = self.fluid.pressure_rate(self.line_volume, f.into_pump_b + q, dvb);
        }
    }

    #[test]
    fn pump_start_switches_in_about_20_ms() {
        // Fig. 2.20: the pump starts against Rp at atmospheric pressure with a free rod. Until
        // the butterfly reaches its stop, the pump flow missing at the cylinder is the volume
        // the butterfly swept, D_pd*theta_s (plus the oil compressed in the lines).
        let d = PassiveDistributor::table_2_1();
        let lines = PumpLines {
            distributor: &d,
            fluid: Fluid::table_2_1(),
            pump_flow: 18.7e-6,
            line_volume: 0.5e-6,
            p_rp: 0.0,
            p_cyl: 0.0,
        };
        let mut x = vec![0.0; 4];
        let (mut rk4, h) = (Rk4::default(), 1e-7);
        let (mut t, mut pumped, mut delivered) = (0.0, 0.0, 0.0);
        while x[0] < d.stroke() && t < 0.05 {
            let q_cyl_before = lines.flows(&x).into_cylinder_b;
            pumped += 0.5 * h * (lines.pump_flow(t) + lines.pump_flow(t + h));
            rk4.step(&lines, t, &mut x, h);
            delivered += 0.5 * h * (q_cyl_before + lines.flows(&x).into_cylinder_b);
            t += h;
        }
        println!(
            "pump start: closed to the stop in {:.1} ms, {:.0} % of the pump flow delivered",
            t * 1e3,
            100.0 * delivered / pumped
        );
        assert!((0.015..0.030).contains(&t), "switching time {t} s");
        let swept = d.butterfly.displacement * x[0];
        let compressed = lines.line_volume / lines.fluid.bulk_modulus * x[3]; // side B started at 0 Pa
        assert!(close(pumped - delivered, swept + compressed, 2e-3, 0.0), "{} vs {}", pumped - delivered, swept);
        // Part of the flow already reaches the cylinder on the way (Fig. 2.20(d)).
        assert!((0.1..0.5).contains(&(delivered / pumped)), "{}", delivered / pumped);
    }

    #[test]
    fn rp_above_the_working_pressure_pushes_the_distributor_off_its_stop() {
        // 2.6.3.1: with E > 0 the distributor must sit at the E > 0 stop (+1 here), which needs
        // p_B > p_A, i.e. a working pressure at the cylinder above P_Rp; "otherwise the passive
        // distributor will not move to its correct position ... and the produced flow by the pump
        // will be lost". At the stop, fed with the pump flow, side A sits near p_Rp and side B
        // near p_cyl.
        let fluid = Fluid::table_2_1();
        let d = PassiveDistributor::table_2_1();
        let (q, p_rp) = (18.7e-6, 10e5); // Table 2.1's Prp = 1 MPa
        let open = d.openings(d.stroke());
        // Steady line pressures at the stop: the pump flow crosses Rp -> A and B -> cylinder B.
        let drop = |area: f64| {
            let (mut lo, mut hi) = (0.0, 1e7);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if fluid.orifice_flow(d.discharge_coefficient, area, mid) < q { lo = mid } else { hi = mid }
            }
            0.5 * (lo + hi)
        };
        let (drop_a, drop_b) = (drop(open.rp_to_pump_a), drop(open.pump_b_to_cylinder_b));
        for p_cyl in [0.5e5, 9.5e5, 11e5, 20e5] {
            let (p_a, p_b) = (p_rp - drop_a, p_cyl + drop_b);
            let f = d.flows(&fluid, d.stroke(), p_a, p_b, p_rp, p_cyl, p_cyl, NO_OUTLET);
            assert!(close(f.into_pump_a, q, 1e-9, 0.0) && close(f.into_pump_b, -q, 1e-9, 0.0));
            let a = d.acceleration(d.stroke(), 0.0, p_a, p_b);
            // Held at the stop exactly when p_cyl > p_Rp - (drop_a + drop_b).
            assert_eq!(a > 0.0, p_cyl > p_rp - drop_a - drop_b, "p_cyl = {p_cyl}: {a}");
        }

        // Dynamics: start at the correct stop with the pump running and a free rod (0.5 bar).
        let p_cyl = 0.5e5;
        let lines = PumpLines { distributor: &d, fluid: fluid.clone(), pump_flow: q, line_volume: 0.5e-6, p_rp, p_cyl };
        let mut x = vec![d.stroke(), 0.0, p_rp - drop_a, p_cyl + drop_b];
        let (mut rk4, h) = (Rk4::default(), 1e-7);
        let mut t = 0.0;
        while t < 0.04 {
            rk4.step(&lines, t + 1.0, &mut x, h); // t + 1 s: the pump ramp is over
            t += h;
        }
        let s = d.position(x[0]);
        assert!(x[1].abs() < 1e-3, "settled: {}", x[1]);
        // It left the stop and throttles: both fed paths partly open, the pump's pressure rise
        // p_B - p_A is gone and the whole p_Rp - p_cyl is dropped in the distributor, half in
        // each equal orifice (same area, same flow).
        println!(
            "Rp {p_rp} Pa, cylinder {p_cyl} Pa: settles at s = {s:.3}, p_A = {:.0} Pa, p_B = {:.0} Pa",
            x[2], x[3]
        );
        assert!(0.0 < s && s < 0.5, "s = {s}");
        assert!((x[3] - x[2]).abs() < 1e-3 * p_rp, "p_B - p_A = {}", x[3] - x[2]);
        assert!(close(x[2], 0.5 * (p_rp + p_cyl), 1e-3, 0.0), "p_A = {}", x[2]);
        // The pump flow still goes from Rp through the pump to cylinder B: the pump adds no
        // energy, Rp alone drives the cylinder through the throttled orifices.
        let f = lines.flows(&x);
        assert!(close(f.into_cylinder_b, q, 1e-3, 0.0) && close(f.into_rp, -q, 1e-3, 0.0));
        let area = d.openings(x[0]).rp_to_pump_a;
        let expected = q / (d.discharge_coefficient * (2.0 * 0.5 * (p_rp - p_cyl) / fluid.density).sqrt());
        assert!(close(area, expected, 1e-3, 0.0), "{area} vs {expected}");

        // With the working pressure above p_Rp it stays at the stop.
        let lines = PumpLines { p_cyl: 20e5, ..lines };
        let mut x = vec![d.stroke(), 0.0, p_rp - drop_a, 20e5 + drop_b];
        let mut t = 0.0;
        while t < 0.01 {
            rk4.step(&lines, t + 1.0, &mut x, h);
            t += h;
        }
        assert_eq!(d.position(x[0]), 1.0);
    }
}
