//! Friction between the pump pistons and the rotor, from the force and torque balance of one
//! piston (thesis 3.3, (3.5)-(3.23)). The derivation, the results against Figs. 3.10-3.11 and
//! the departures from the thesis' text are in docs/model.md.
//!
//! Each piston (diameter Dp, length lp, mass m) slides in a radial slot of the rotor; its
//! spherical tip (radius rpt) rolls on the carriage ring (radius Rc), offset by the
//! eccentricity E. Kinematics:
//! - contact angle (3.5)-(3.6): (Rc - rpt)*sin(beta) = E*sin(theta);
//! - stroke x_p = -E*cos(theta) (2.47), the small-E form the rest of the model uses; it
//!   accelerates at x_p'' = 2*E'*omega*sin(theta) + E*omega^2*cos(theta) (E'' neglected;
//!   reconstructed);
//! - it stands out by lp_out = x_p + Emax (Fig. 3.3) and tilts in its diametral play 2*cl by
//!   alpha = arctan(2*cl/(lp - lp_out)) (3.1).
//!
//! Forces, in a frame at the piston bottom o (x along the axis, outwards; y in the direction
//! of rotation): pressure Fpr = Sp*p (3.7), p above the case; centrifugal Fcg = m*omega^2*OG
//! (3.8) with OG = Rc - lp + oG + x_p (reconstructed); Coriolis Fco (3.9); inertia Fma (3.10);
//! the carriage contact Nc through the tip centre with Tc = mu_pc*Nc (3.11) at (dX, -dY)
//! (3.20)-(3.21); the slot reactions Nt (top edge, x = lp - lp_out) and Nb (bottom edge) with
//! their frictions Tt, Tb = mu_pr*N (3.12)-(3.13). The projections (3.14)-(3.17) and torques
//! about o (3.18)-(3.19) are three linear equations in Nc, Nt, Nb, solved by Cramer's rule. The
//! tilt direction kappa (Fig. 3.8) is the sign of the torque of pressure, inertia and carriage
//! contact (3.3.3); a configuration with a negative normal force is not stable, and the other
//! kappa is tried.
//!
//! Where this differs from the printed text:
//! - (3.19): tau_Nt's Dp/2 term has the sign +kappa (corrected), and the lever arm of Fco and
//!   Fcg ("OrG") is oG = lp/2 (reconstructed).
//! - The piston lying flat against one wall ([`Contact::Flat`]), crossing its play
//!   ([`Contact::Crossing`]) and its tip lifting off the ring ([`Contact::LiftOff`]) are
//!   reconstructed; the last is outside the thesis' assumption 3.3.1.
//! - The top edge stays at lp - lp_out (3.1), (3.19) even where the slot's mouth faces the
//!   rounded tip: the thesis' form is kept.
//!
//! Power: W_L = |Tt*x_p'| + |Tb*x_p'| (3.22), the piston-rotor friction only (the thesis sets
//! mu_pc = 0: the ring follows the rotor; mu_pc stays a parameter, default 0). The pump's mean
//! loss is N/(2*pi) times the integral of W_L over a revolution (3.23), each piston at p_out
//! while it delivers (x_p' < 0) and at p_in while it takes in.
//!
//! [`FrictionLaw`] is the reduced mean law of the averaged pump: with a fixed tilt pattern the
//! balance is linear in the loads, so the mean loss is N*omega*E^2 times a sum of pressure and
//! inertia terms whose coefficients are fitted to the full balance. It is smooth in p and E and
//! costs nanoseconds; the full balance gives each piston's loss in the per-piston pump, and the
//! ripple of Fig. 3.10.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PistonFriction {
    /// Piston diameter Dp [m] (Table 2.1: 5 mm).
    pub piston_diameter: f64,
    /// Piston length lp [m] (Table 2.1: 0.27 cm).
    pub piston_length: f64,
    /// Radius rpt [m] of the spherical piston tip (3.3.1: 6 mm).
    pub tip_radius: f64,
    /// Inner radius Rc [m] of the carriage ring (chapter 3: 7.5 mm).
    pub carriage_radius: f64,
    /// Piston mass m_pi [kg] (Table 2.1: 0.45 g).
    pub piston_mass: f64,
    /// Height oG [m] of the piston's centre of mass above its bottom (reconstructed: lp/2).
    pub centre_of_mass_height: f64,
    /// Maximum eccentricity Emax [m] (Table 2.1: 0.05 cm); the piston is flush at x_p = -Emax.
    pub max_eccentricity: f64,
    /// Radial clearance cl [m] between piston and slot, for the tilt (3.1) (10 um).
    pub clearance: f64,
    /// Piston-rotor friction coefficient mu_pr (3.3.3: 0.1, lubricated steel on steel).
    pub mu_rotor: f64,
    /// Piston tip-carriage friction coefficient mu_pc (3.3.3: 0, the ring follows the rotor).
    pub mu_carriage: f64,
}

/// How the piston sits in its slot at one angle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contact {
    /// Tilted against the top edge and the opposite wall (the thesis' configurations).
    Tilted,
    /// Flat against one wall, touching it at the top and at the bottom: the lateral load falls
    /// between the two (reconstructed; only with mu_pc > 0 in the tests).
    Flat,
    /// Crossing its play: no slot reaction (reconstructed).
    Crossing,
    /// Axial load negative: the tip has left the carriage ring (reconstructed).
    LiftOff,
}

/// The solved balance of one piston at one angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PistonBalance {
    pub contact: Contact,
    /// Tilt direction kappa (+-1) if [`Contact::Tilted`], side sigma of the wall if
    /// [`Contact::Flat`], 0 otherwise.
    pub kappa: f64,
    /// Carriage normal force Nc [N].
    pub carriage_normal: f64,
    /// Top-edge normal force Nt [N].
    pub top_normal: f64,
    /// Bottom normal force Nb [N].
    pub bottom_normal: f64,
    /// Contact angle beta [rad] (3.6).
    pub contact_angle: f64,
    /// Tilt alpha [rad] (3.1), unsigned.
    pub tilt: f64,
    /// Sliding velocity x_p' [m/s] of the piston in its slot.
    pub sliding_velocity: f64,
    /// Friction power W_L [W] (3.22).
    pub power: f64,
}

/// Kinematics and applied loads of one piston at one angle.
#[derive(Clone, Copy, Debug)]
struct Loads {
    x_dot: f64,
    sin_b: f64,
    cos_b: f64,
    guide: f64, // lp - lp_out, the lever arm of the top edge
    sin_a: f64,
    cos_a: f64,
    sign: f64, // sign of x_p', 0 at rest
    f_pr: f64,
    f_cg: f64,
    f_co: f64,
    f_ma: f64,
    d_x: f64,
    d_y: f64,
}

/// Quadrature points per revolution of [`PistonFriction::mean_friction_power`] (midpoint rule).
pub const QUADRATURE_POINTS: usize = 720;

impl PistonFriction {
    pub fn table_2_1() -> Self {
        Self {
            piston_diameter: 5e-3,
            piston_length: 2.7e-3,
            tip_radius: 6e-3,
            carriage_radius: 7.5e-3,
            piston_mass: 0.45e-3,
            centre_of_mass_height: 1.35e-3,
            max_eccentricity: 0.05e-2,
            clearance: 10e-6,
            mu_rotor: 0.1,
            mu_carriage: 0.0,
        }
    }

    /// Piston area Sp = pi*Dp^2/4 [m2].
    #[inline]
    pub fn piston_area(&self) -> f64 {
        0.25 * PI * self.piston_diameter * self.piston_diameter
    }

    /// Contact angle beta [rad] at shaft angle theta and eccentricity E (3.6).
    #[inline]
    pub fn contact_angle(&self, theta: f64, e: f64) -> f64 {
        (e * theta.sin() / (self.carriage_radius - self.tip_radius)).clamp(-1.0, 1.0).asin()
    }

    #[inline]
    fn loads(&self, theta: f64, e: f64, e_dot: f64, omega: f64, p: f64) -> Loads {
        self.loads_at(theta.sin_cos(), e, e_dot, omega, p)
    }

    /// [`Self::loads`] at (sin, cos) of the shaft angle.
    #[inline]
    fn loads_at(&self, (s, c): (f64, f64), e: f64, e_dot: f64, omega: f64, p: f64) -> Loads {
        let m = self.piston_mass;
        let x_p = -e * c; // (2.47)
        let x_dot = -e_dot * c + e * omega * s;
        let x_ddot = 2.0 * e_dot * omega * s + e * omega * omega * c;
        let sin_b = (e * s / (self.carriage_radius - self.tip_radius)).clamp(-1.0, 1.0); // (3.5)
        let cos_b = (1.0 - sin_b * sin_b).sqrt();
        let guide = self.piston_length - (x_p + self.max_eccentricity);
        let play = 2.0 * self.clearance;
        let hyp = (guide * guide + play * play).sqrt(); // (3.1): tan(alpha) = 2*cl/guide
        let og = self.carriage_radius - self.piston_length + self.centre_of_mass_height + x_p;
        Loads {
            x_dot,
            sin_b,
            cos_b,
            guide,
            sin_a: play / hyp,
            cos_a: guide / hyp,
            sign: if x_dot > 0.0 {
                1.0
            } else if x_dot < 0.0 {
                -1.0
            } else {
                0.0
            },
            f_pr: self.piston_area() * p,                              // (3.7)
            f_cg: m * omega * omega * og,                              // (3.8)
            f_co: -2.0 * m * omega * x_dot,                            // (3.9)
            f_ma: m * x_ddot,                                          // (3.10)
            d_x: self.piston_length - self.tip_radius * (1.0 - cos_b), // (3.20)
            d_y: self.tip_radius * sin_b,                              // (3.21)
        }
    }

    /// The balance (3.14), (3.16), (3.18) as a 3x3 system in (Nc, Nt, Nb), assembled from the
    /// force directions and points of application, solved by Cramer's rule; None if singular.
    /// Slot contacts: the top reaction pushes along -top*y_s on the side y = +top*Dp/2, the
    /// bottom one along +bottom*y_s on the side y = -bottom*Dp/2; the slot axes (x_s, y_s) are
    /// the piston's turned back by the tilt. Tilted by kappa: top = bottom = kappa, tilt
    /// kappa*alpha (3.1). Flat against the +sigma wall: top = sigma, bottom = -sigma, no tilt.
    #[inline]
    fn solve(&self, l: &Loads, top: f64, bottom: f64, tilted: bool) -> Option<[f64; 3]> {
        let (a, b) = self.system(l, top, bottom, tilted);
        let det = det3(&a);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let mut x = [0.0; 3];
        for (j, xj) in x.iter_mut().enumerate() {
            let mut aj = a;
            for i in 0..3 {
                aj[i][j] = b[i];
            }
            *xj = det3(&aj) / det;
        }
        Some(x)
    }

    /// Matrix (rows x, y, torque; columns Nc, Nt, Nb) and right-hand side of [`Self::solve`].
    #[inline]
    fn system(&self, l: &Loads, top: f64, bottom: f64, tilted: bool) -> ([[f64; 3]; 3], [f64; 3]) {
        let (sa, ca) = if tilted { (top * l.sin_a, l.cos_a) } else { (0.0, 1.0) };
        let slot_x = [ca, -sa];
        let slot_y = [sa, ca];
        let (mu, s) = (self.mu_rotor, l.sign);
        let half_d = 0.5 * self.piston_diameter;
        let og = self.centre_of_mass_height;
        // Generalised force (x, y, torque about o) of a force f applied at r.
        let wrench = |f: [f64; 2], r: [f64; 2]| [f[0], f[1], r[0] * f[1] - r[1] * f[0]];
        let add = |a: [f64; 3], b: [f64; 3]| [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
        let friction = [-mu * s * slot_x[0], -mu * s * slot_x[1]]; // (3.12)-(3.13), per unit N
        // Nc (3.15), (3.17) through the tip centre and Tc = mu_pc*Nc (3.11), at (dX, -dY).
        let contact = [l.d_x, -l.d_y];
        let mc = self.mu_carriage;
        let col_c = wrench([-l.cos_b - mc * l.sin_b, l.sin_b - mc * l.cos_b], contact);
        let at_top = [l.guide, top * half_d];
        let col_t = add(wrench([-top * slot_y[0], -top * slot_y[1]], at_top), wrench(friction, at_top));
        let at_bottom = [0.0, -bottom * half_d];
        let col_b = add(wrench([bottom * slot_y[0], bottom * slot_y[1]], at_bottom), wrench(friction, at_bottom));
        // Known loads: Fpr at o (3.7), Fcg along the slot (3.8), Fco (3.9) and -Fma (3.10) at G.
        let at_g = [og, 0.0];
        let known = add(
            add(wrench([l.f_pr, 0.0], [0.0, 0.0]), wrench([l.f_cg * slot_x[0], l.f_cg * slot_x[1]], at_g)),
            wrench([-l.f_ma, l.f_co], at_g),
        );
        let a = [[col_c[0], col_t[0], col_b[0]], [col_c[1], col_t[1], col_b[1]], [col_c[2], col_t[2], col_b[2]]];
        (a, [-known[0], -known[1], -known[2]])
    }

    /// Solves the force and torque balance of one piston at shaft angle theta [rad] for the
    /// eccentricity E [m], its rate E' [m/s], the shaft speed omega [rad/s] and the chamber
    /// pressure p [Pa] above the case. No allocation; at most four 3x3 solves.
    pub fn balance(&self, theta: f64, e: f64, e_dot: f64, omega: f64, p: f64) -> PistonBalance {
        let l = self.loads(theta, e, e_dot, omega, p);
        PistonBalance { contact_angle: l.sin_b.asin(), tilt: l.sin_a.asin(), ..self.reactions(&l) }
    }

    /// The reactions and the friction power of the balance at the loads `l`; the angles it
    /// reports (contact_angle, tilt) left 0: [`Self::balance`] adds them, the friction power
    /// of every piston at every stage needs no arcsine.
    #[inline]
    fn reactions(&self, l: &Loads) -> PistonBalance {
        let mut out = PistonBalance {
            contact: Contact::LiftOff,
            kappa: 0.0,
            carriage_normal: 0.0,
            top_normal: 0.0,
            bottom_normal: 0.0,
            contact_angle: 0.0,
            tilt: 0.0,
            sliding_velocity: l.x_dot,
            power: 0.0,
        };
        let axial = l.f_pr - l.f_ma + l.f_cg * l.cos_a;
        if axial <= 0.0 {
            return out;
        }
        // Tilt from the torque of pressure, inertia and the carriage contact alone (3.3.3);
        // the wall a flat piston lies against from the lateral load.
        let mc = self.mu_carriage;
        let nc0 = axial / (l.cos_b + mc * l.sin_b);
        let torque0 = l.f_co * self.centre_of_mass_height
            + nc0 * (l.sin_b * l.d_x - l.cos_b * l.d_y - mc * (l.cos_b * l.d_x + l.sin_b * l.d_y));
        let lateral0 = l.f_co + nc0 * (l.sin_b - mc * l.cos_b);
        let kappa = if torque0 < 0.0 { -1.0 } else { 1.0 };
        let sigma = if lateral0 < 0.0 { -1.0 } else { 1.0 };
        let tol = -1e-12 * (axial + l.f_co.abs());
        let configurations =
            [(Contact::Tilted, kappa), (Contact::Tilted, -kappa), (Contact::Flat, sigma), (Contact::Flat, -sigma)];
        for (contact, k) in configurations {
            let tilted = contact == Contact::Tilted;
            let bottom = if tilted { k } else { -k };
            if let Some([nc, nt, nb]) = self.solve(l, k, bottom, tilted)
                && nc >= tol
                && nt >= tol
                && nb >= tol
            {
                out.contact = contact;
                out.kappa = k;
                out.carriage_normal = nc;
                out.top_normal = nt;
                out.bottom_normal = nb;
                out.power = self.mu_rotor * (nt.abs() + nb.abs()) * l.x_dot.abs(); // (3.22)
                return out;
            }
        }
        out.contact = Contact::Crossing;
        out.carriage_normal = nc0;
        out
    }
    /// Friction power W_L [W] of one piston (3.22); arguments as [`PistonFriction::balance`].
    #[inline]
    pub fn friction_power(&self, theta: f64, e: f64, e_dot: f64, omega: f64, p_piston: f64) -> f64 {
        self.friction_power_at(theta.sin_cos(), e, e_dot, omega, p_piston)
    }

    /// [`Self::friction_power`] at (sin, cos) of the shaft angle, which the per-piston pump
    /// has from its rotation formulas.
    #[inline]
    pub fn friction_power_at(&self, sin_cos: (f64, f64), e: f64, e_dot: f64, omega: f64, p_piston: f64) -> f64 {
        self.reactions(&self.loads_at(sin_cos, e, e_dot, omega, p_piston)).power
    }

    /// Mean power over a revolution [W] of the delivery (or intake) half of one piston:
    /// 1/(2*pi) * integral of W_L over the angles where x_p' < 0 (or >= 0), at steady E.
    fn half_mean(&self, e: f64, omega: f64, p: f64, delivery: bool) -> f64 {
        let n = QUADRATURE_POINTS;
        let mut sum = 0.0;
        for i in 0..n {
            let theta = 2.0 * PI * (i as f64 + 0.5) / n as f64;
            let delivering = e * omega * theta.sin() < 0.0;
            if delivering == delivery {
                sum += self.friction_power(theta, e, 0.0, omega, p);
            }
        }
        sum / n as f64
    }

    /// Mean friction power [W] of an N-piston pump over a revolution (3.23) at steady
    /// eccentricity E [m] and shaft speed omega [rad/s]; each piston sees p_out while it
    /// delivers (x_p' < 0) and p_in while it takes in (gauge, above the case [Pa]).
    /// Midpoint rule on [`QUADRATURE_POINTS`] angles.
    pub fn mean_friction_power(&self, pistons: u32, e: f64, omega: f64, p_out: f64, p_in: f64) -> f64 {
        pistons as f64 * (self.half_mean(e, omega, p_out, true) + self.half_mean(e, omega, p_in, false))
    }
}

#[inline]
fn det3(a: &[[f64; 3]; 3]) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}

/// Reduced mean friction law, fitted to the full balance (module doc):
/// P = N*|omega|*E^2 * (max(0, Sp*A_d*p_out + m*omega^2*G_d) + max(0, Sp*A_i*p_in + m*omega^2*G_i)),
/// each coefficient a quadratic c0 + c1*eps + c2*eps^2 in eps = |E|/Emax.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrictionLaw {
    /// Piston area Sp [m2].
    pub piston_area: f64,
    /// Piston mass m [kg].
    pub piston_mass: f64,
    /// Emax [m], the scale of eps.
    pub max_eccentricity: f64,
    /// A_d [1/m]: pressure coefficient of the delivery half.
    pub delivery_pressure: [f64; 3],
    /// A_i [1/m]: pressure coefficient of the intake half.
    pub intake_pressure: [f64; 3],
    /// G_d [-]: inertia coefficient of the delivery half.
    pub delivery_inertia: [f64; 3],
    /// G_i [-]: inertia coefficient of the intake half.
    pub intake_inertia: [f64; 3],
}

impl FrictionLaw {
    /// Fits the law to the full balance of `f` (about 10^4 balances: call it once, at set-up).
    /// The pressure coefficients come from the difference between 50 bar and 0 bar, the
    /// inertia ones from 0 bar, at 3000 rpm and E/Emax = 1/3, 2/3, 1.
    pub fn fit(f: &PistonFriction) -> Self {
        let omega = 3000.0 * 2.0 * PI / 60.0;
        let p_ref = 50e5;
        let nodes = [1.0 / 3.0, 2.0 / 3.0, 1.0];
        let (sp, m) = (f.piston_area(), f.piston_mass);
        let mut samples = [[0.0; 3]; 4]; // A_d, A_i, G_d, G_i at each node
        for (k, eps) in nodes.iter().enumerate() {
            let e = eps * f.max_eccentricity;
            let scale = omega * e * e;
            for (half, delivery) in [(0, true), (1, false)] {
                let p0 = f.half_mean(e, omega, 0.0, delivery);
                let p1 = f.half_mean(e, omega, p_ref, delivery);
                samples[half][k] = (p1 - p0) / (scale * sp * p_ref);
                samples[2 + half][k] = p0 / (scale * m * omega * omega);
            }
        }
        let fit = |y: [f64; 3]| quadratic_through(nodes, y);
        Self {
            piston_area: sp,
            piston_mass: m,
            max_eccentricity: f.max_eccentricity,
            delivery_pressure: fit(samples[0]),
            intake_pressure: fit(samples[1]),
            delivery_inertia: fit(samples[2]),
            intake_inertia: fit(samples[3]),
        }
    }

    /// The law fitted to [`PistonFriction::table_2_1`].
    pub fn table_2_1() -> Self {
        Self::fit(&PistonFriction::table_2_1())
    }

    /// Mean friction power [W] of an N-piston pump (same arguments as
    /// [`PistonFriction::mean_friction_power`]). No allocation, no iteration.
    #[inline]
    pub fn mean_power(&self, pistons: u32, e: f64, omega: f64, p_out: f64, p_in: f64) -> f64 {
        let eps = e.abs() / self.max_eccentricity;
        let poly = |c: &[f64; 3]| c[0] + eps * (c[1] + eps * c[2]);
        let w = omega.abs();
        let inertia = self.piston_mass * w * w;
        let delivery =
            self.piston_area * poly(&self.delivery_pressure) * p_out + inertia * poly(&self.delivery_inertia);
        let intake = self.piston_area * poly(&self.intake_pressure) * p_in + inertia * poly(&self.intake_inertia);
        pistons as f64 * w * e * e * (delivery.max(0.0) + intake.max(0.0))
    }
}

/// Coefficients (c0, c1, c2) of the parabola through (x_k, y_k).
fn quadratic_through(x: [f64; 3], y: [f64; 3]) -> [f64; 3] {
    // Newton divided differences, then expanded.
    let d01 = (y[1] - y[0]) / (x[1] - x[0]);
    let d12 = (y[2] - y[1]) / (x[2] - x[1]);
    let c2 = (d12 - d01) / (x[2] - x[0]);
    let c1 = d01 - c2 * (x[0] + x[1]);
    let c0 = y[0] - x[0] * (c1 + c2 * x[0]);
    [c0, c1, c2]
}

#[cfg(test)]
mod tests {
    use super::*;

    const OMEGA: f64 = 3000.0 * 2.0 * PI / 60.0; // Table 2.1
    const EMAX: f64 = 0.05e-2;
    const BAR: f64 = 1e5;

    /// Sum of forces (x, y) and of torques about o, from the force vectors and their points of
    /// application (Fig. 3.7), written independently of the projected equations in `solve`.
    fn residual(f: &PistonFriction, theta: f64, e: f64, e_dot: f64, omega: f64, p: f64) -> ([f64; 3], f64) {
        let b = f.balance(theta, e, e_dot, omega, p);
        let (s, c) = theta.sin_cos();
        let m = f.piston_mass;
        let (lp, rpt, og) = (f.piston_length, f.tip_radius, f.centre_of_mass_height);
        let x_p = -e * c;
        let x_dot = -e_dot * c + e * omega * s;
        let x_ddot = 2.0 * e_dot * omega * s + e * omega * omega * c;
        let beta = b.contact_angle;
        let guide = lp - x_p - f.max_eccentricity;
        let alpha = (2.0 * f.clearance / guide).atan();
        let k = b.kappa;
        let sign = x_dot.signum();
        // Which side each slot contact is on and how the piston is turned in its slot.
        let (top, bottom, turn) = match b.contact {
            Contact::Tilted => (k, k, k * alpha),
            Contact::Flat => (k, -k, 0.0),
            _ => (0.0, 0.0, 0.0),
        };
        let slot_x = [turn.cos(), -turn.sin()];
        let slot_y = [turn.sin(), turn.cos()];
        let half_d = 0.5 * f.piston_diameter;
        let contact = [lp - rpt * (1.0 - beta.cos()), -rpt * beta.sin()];
        let tc = f.mu_carriage * b.carriage_normal;
        let (nt, nb) = (b.top_normal, b.bottom_normal);
        let (tt, tb) = (f.mu_rotor * nt, f.mu_rotor * nb);
        let fcg = m * omega * omega * (f.carriage_radius - lp + og + x_p);
        let (at_top, at_bottom) = ([guide, top * half_d], [0.0, -bottom * half_d]);
        let forces: [([f64; 2], [f64; 2]); 10] = [
            ([f.piston_area() * p, 0.0], [0.0, 0.0]),        // Fpr
            ([-m * x_ddot, 0.0], [og, 0.0]),                 // Fma
            ([fcg * slot_x[0], fcg * slot_x[1]], [og, 0.0]), // Fcg
            ([0.0, -2.0 * m * omega * x_dot], [og, 0.0]),    // Fco
            ([-b.carriage_normal * beta.cos(), b.carriage_normal * beta.sin()], contact), // Nc
            ([-tc * beta.sin(), -tc * beta.cos()], contact), // Tc
            ([-top * nt * slot_y[0], -top * nt * slot_y[1]], at_top), // Nt
            ([bottom * nb * slot_y[0], bottom * nb * slot_y[1]], at_bottom), // Nb
            ([-sign * tt * slot_x[0], -sign * tt * slot_x[1]], at_top), // Tt
            ([-sign * tb * slot_x[0], -sign * tb * slot_x[1]], at_bottom), // Tb
        ];
        let mut sum = [0.0; 3];
        let mut scale = 0.0f64;
        for (force, at) in forces {
            sum[0] += force[0];
            sum[1] += force[1];
            sum[2] += at[0] * force[1] - at[1] * force[0];
            scale = scale.max(force[0].abs()).max(force[1].abs());
        }
        (sum, scale)
    }

    #[test]
    fn force_and_torque_balance_closes() {
        let table = PistonFriction::table_2_1();
        let sliding_tip = PistonFriction { mu_carriage: 0.05, ..table.clone() };
        let mut flat = 0;
        for f in [&table, &sliding_tip] {
            for theta in [0.3, 1.0, PI / 2.0, 2.5, 3.5, 4.2, 3.0 * PI / 2.0, 5.5, 6.1] {
                for (e, e_dot) in [(EMAX, 0.0), (0.4 * EMAX, 0.0), (0.7 * EMAX, 0.3)] {
                    for p in [1.0 * BAR, 20.0 * BAR, 50.0 * BAR, 100.0 * BAR] {
                        let b = f.balance(theta, e, e_dot, OMEGA, p);
                        // The thesis' geometry (mu_pc = 0) is always tilted at these angles.
                        if f.mu_carriage == 0.0 {
                            assert_eq!(b.contact, Contact::Tilted, "theta={theta} e={e} p={p}");
                        } else {
                            assert!(matches!(b.contact, Contact::Tilted | Contact::Flat), "{b:?}");
                            flat += (b.contact == Contact::Flat) as usize;
                        }
                        let (r, scale) = residual(f, theta, e, e_dot, OMEGA, p);
                        assert!(r[0].abs() < 1e-12 * scale && r[1].abs() < 1e-12 * scale, "{r:?} / {scale}");
                        assert!(r[2].abs() < 1e-12 * scale * f.piston_length, "{r:?} / {scale}");
                        assert!(b.carriage_normal >= 0.0 && b.top_normal >= 0.0 && b.bottom_normal >= 0.0);
                    }
                }
            }
        }
        assert!(flat > 0, "the flat configuration was not exercised");
    }

    #[test]
    fn assembled_equations_are_the_thesis_projections() {
        // (3.14)-(3.19) as printed, for both tilts and both sliding directions; tau_Nt with the
        // corrected sign of its Dp/2 term (module doc).
        let f = PistonFriction { mu_carriage: 0.07, ..PistonFriction::table_2_1() };
        let (mu, mc, half_d, og) = (f.mu_rotor, f.mu_carriage, 0.5 * f.piston_diameter, f.centre_of_mass_height);
        for (theta, e_dot) in [(1.2, 0.0), (4.0, 0.0), (2.0, -0.5)] {
            let l = f.loads(theta, 0.8 * EMAX, e_dot, OMEGA, 30.0 * BAR);
            let (sa, ca, sb, cb, s, lt) = (l.sin_a, l.cos_a, l.sin_b, l.cos_b, l.sign, l.guide);
            let (dx, dy) = (l.d_x, l.d_y);
            for k in [1.0, -1.0] {
                let (a, b) = f.system(&l, k, k, true);
                let thesis = [
                    [-cb - mc * sb, -sa - mu * ca * s, sa - mu * ca * s],
                    [sb - mc * cb, -k * ca + k * mu * sa * s, k * ca + k * mu * sa * s],
                    [
                        sb * dx - cb * dy + mc * (-cb * dx - sb * dy),
                        -k * ca * lt + k * sa * half_d + k * mu * s * (ca * half_d + sa * lt),
                        k * sa * half_d - k * mu * ca * half_d * s,
                    ],
                ];
                let rhs =
                    [-(l.f_pr - l.f_ma + l.f_cg * ca), -(l.f_co - k * l.f_cg * sa), -(l.f_co - k * l.f_cg * sa) * og];
                for i in 0..3 {
                    for j in 0..3 {
                        assert!(
                            (a[i][j] - thesis[i][j]).abs() < 1e-15,
                            "k={k} [{i}][{j}]: {} vs {}",
                            a[i][j],
                            thesis[i][j]
                        );
                    }
                    assert!((b[i] - rhs[i]).abs() < 1e-12 * l.f_pr, "k={k} rhs[{i}]");
                }
            }
        }
    }

    #[test]
    fn contact_angle_reaches_20_degrees_and_stays_on_the_tip() {
        let f = PistonFriction::table_2_1();
        let beta = f.contact_angle(PI / 2.0, EMAX);
        // (3.6): asin(0.5/1.5) = 19.47 deg, "up to 20 degrees" (3.3.1, Fig. 3.6c).
        assert!((beta.to_degrees() - (1.0f64 / 3.0).asin().to_degrees()).abs() < 1e-12);
        assert!((beta.to_degrees() - 20.0).abs() < 1.0);
        // (3.24): the contact stays on the tip, sin(beta) < (Dp/2)/rpt.
        assert!(beta.sin() < 0.5 * f.piston_diameter / f.tip_radius);
        assert_eq!(f.contact_angle(0.0, EMAX), 0.0);
    }

    #[test]
    fn tilt_is_negative_on_intake_and_positive_on_delivery_as_fig_3_9() {
        // Fig. 3.9: the torque (hence kappa) is negative in the first half (intake) and
        // positive in the second (delivery).
        let f = PistonFriction::table_2_1();
        for i in 1..36 {
            let intake = PI * i as f64 / 36.0;
            assert_eq!(f.balance(intake, EMAX, 0.0, OMEGA, 1.0 * BAR).kappa, -1.0, "theta={intake}");
            assert_eq!(f.balance(intake + PI, EMAX, 0.0, OMEGA, 50.0 * BAR).kappa, 1.0, "theta={}", intake + PI);
        }
    }

    #[test]
    fn thirty_pistons_lose_about_20_w_at_50_bar() {
        // Fig. 3.11: 30 pistons, E = Emax, "up to 20 W" at 50 bar. The speed is not given in
        // chapter 3: Table 2.1's 3000 rpm. The intake, "1 bar", is the atmospheric reservoir,
        // 0 Pa gauge (as for Fig. 3.4). The figure's grid is 10 W over 0..40 W: its curve is read
        // to about 2 W, hence 20 W +- 2 W; at 100 bar it ends near the top of the axis, 40 +- 4 W.
        let f = PistonFriction::table_2_1();
        let p50 = f.mean_friction_power(30, EMAX, OMEGA, 50.0 * BAR, 0.0);
        assert!((p50 - 20.0).abs() < 2.0, "{p50} W");
        let p100 = f.mean_friction_power(30, EMAX, OMEGA, 100.0 * BAR, 0.0);
        assert!((p100 - 40.0).abs() < 4.0, "{p100} W");
        // Reading the intake as 1 bar gauge adds well under the tolerance.
        let p50_gauge = f.mean_friction_power(30, EMAX, OMEGA, 50.0 * BAR, 1.0 * BAR);
        assert!(p50_gauge > p50 && p50_gauge - p50 < 0.5);
        // Fig. 3.10: one piston's instantaneous loss peaks near the top of its 0..6 W axis at 100 bar.
        let peak = (1..360)
            .map(|i| f.friction_power(PI + PI * i as f64 / 360.0, EMAX, 0.0, OMEGA, 100.0 * BAR))
            .fold(0.0, f64::max);
        assert!(peak > 4.5 && peak < 6.5, "{peak} W");
    }

    #[test]
    fn loss_grows_with_pressure_and_vanishes_without_eccentricity() {
        let f = PistonFriction::table_2_1();
        let mut last = -1.0;
        for i in 0..=20 {
            let p = 5.0 * BAR * i as f64;
            let w = f.mean_friction_power(20, EMAX, OMEGA, p, 0.0);
            assert!(w > last, "p={p}: {w} after {last}");
            last = w;
        }
        // E = 0: no contact angle, no sliding, no loss, whatever the pressure.
        for theta in [0.5, 2.0, 4.0] {
            assert_eq!(f.friction_power(theta, 0.0, 0.0, OMEGA, 100.0 * BAR), 0.0);
        }
        assert_eq!(f.mean_friction_power(20, 0.0, OMEGA, 100.0 * BAR, 1.0 * BAR), 0.0);
    }

    #[test]
    fn without_pressure_only_inertia_remains() {
        let f = PistonFriction::table_2_1();
        // p = 0: centrifugal, Coriolis and acceleration forces alone, a few percent of the loss
        // at 50 bar; they scale with m*omega^2 and the sliding speed with omega: omega^3.
        let w3000 = f.mean_friction_power(30, EMAX, OMEGA, 0.0, 0.0);
        let w6000 = f.mean_friction_power(30, EMAX, 2.0 * OMEGA, 0.0, 0.0);
        assert!(w3000 > 0.0 && w3000 < 0.05 * f.mean_friction_power(30, EMAX, OMEGA, 50.0 * BAR, 0.0));
        assert!((w6000 / w3000 - 8.0).abs() < 1e-9, "{}", w6000 / w3000);
        // And without mass nothing remains.
        let massless = PistonFriction { piston_mass: 0.0, ..f.clone() };
        assert_eq!(massless.mean_friction_power(30, EMAX, OMEGA, 0.0, 0.0), 0.0);
        // Nor without friction coefficient.
        let frictionless = PistonFriction { mu_rotor: 0.0, ..f.clone() };
        assert_eq!(frictionless.mean_friction_power(30, EMAX, OMEGA, 50.0 * BAR, 1.0 * BAR), 0.0);
    }

    #[test]
    fn slot_reactions_are_the_lever_of_the_tip_centre() {
        // Small-angle check of the mechanism (module doc), without friction and inertia:
        // Nc passes through the tip centre rpt - lp behind the bottom, so the lateral load
        // S = Nc*sin(beta) is carried by Nt = S*(rpt - lp)/guide and Nb = Nt + S.
        let f = PistonFriction { mu_rotor: 0.0, piston_mass: 0.0, clearance: 1e-12, ..PistonFriction::table_2_1() };
        let theta = 4.0;
        let b = f.balance(theta, EMAX, 0.0, OMEGA, 50.0 * BAR);
        let lateral = b.carriage_normal * b.contact_angle.sin();
        assert!((b.carriage_normal * b.contact_angle.cos() / (f.piston_area() * 50.0 * BAR) - 1.0).abs() < 1e-6);
        let guide = f.piston_length - (-EMAX * theta.cos() + EMAX);
        let nt = lateral.abs() * (f.tip_radius - f.piston_length) / guide;
        assert!((b.top_normal / nt - 1.0).abs() < 1e-6);
        assert!((b.bottom_normal / (nt + lateral.abs()) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn crossing_and_lift_off_are_confined_to_where_the_thesis_cannot_apply() {
        let f = PistonFriction::table_2_1();
        // The piston crosses its play only where the lateral load is of the order of the
        // centrifugal force times the tilt, m*omega^2*OG*alpha: within a degree of theta = 0 and
        // pi at p = 0, less with pressure. Under 1 % of the revolution, where x_p' ~ 0 anyway.
        for p in [0.0, 1.0 * BAR, 50.0 * BAR] {
            let crossing = (0..3600)
                .filter(|i| {
                    let theta = 2.0 * PI * (*i as f64 + 0.5) / 3600.0;
                    f.balance(theta, EMAX, 0.0, OMEGA, p).contact != Contact::Tilted
                })
                .count();
            assert!(crossing <= 36, "p={p}: {crossing} of 3600 angles not tilted");
        }
        // Well below the case pressure the tip leaves the ring.
        let b = f.balance(1.0, EMAX, 0.0, OMEGA, -0.5 * BAR);
        assert_eq!((b.contact, b.power), (Contact::LiftOff, 0.0));
    }

    #[test]
    fn reduced_law_follows_the_full_balance_over_the_operating_range() {
        let f = PistonFriction::table_2_1();
        let law = FrictionLaw::fit(&f);
        // 0..100 bar, 0..Emax (and a 5 % hard-stop overshoot), 1000..6000 rpm, 0 or 1 bar intake.
        // Within 2 % down to E = 0.1*Emax (1.3 % at worst, inertia alone at 0 bar); below, the
        // play-crossing angles widen as the lateral load falls with E, the relative error of the
        // inertia-only loss grows (14 % at 0.02*Emax) but the loss itself is below 1 mW.
        for rpm in [1000.0, 2000.0, 3000.0, 4500.0, 6000.0] {
            let omega = rpm * 2.0 * PI / 60.0;
            for eps in [0.02, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0, 1.05] {
                for p_out in [0.0, 1.0, 5.0, 10.0, 25.0, 50.0, 75.0, 100.0] {
                    for p_in in [0.0, 1.0] {
                        let full = f.mean_friction_power(20, eps * EMAX, omega, p_out * BAR, p_in * BAR);
                        let reduced = law.mean_power(20, eps * EMAX, omega, p_out * BAR, p_in * BAR);
                        let at = format!("{rpm} rpm, E={eps}*Emax, {p_out}/{p_in} bar: {reduced} vs {full}");
                        if eps >= 0.1 {
                            assert!((reduced / full - 1.0).abs() < 0.02, "{at}");
                        } else {
                            assert!((reduced - full).abs() < 1e-3, "{at}");
                        }
                    }
                }
            }
        }
        assert_eq!(law.mean_power(20, 0.0, OMEGA, 50.0 * BAR, BAR), 0.0);
        // Symmetric in E (the halves swap) and in the direction of rotation.
        let a = law.mean_power(20, 0.6 * EMAX, OMEGA, 50.0 * BAR, BAR);
        assert_eq!(law.mean_power(20, -0.6 * EMAX, -OMEGA, 50.0 * BAR, BAR), a);
        let full_neg = f.mean_friction_power(20, -0.6 * EMAX, OMEGA, 50.0 * BAR, BAR);
        assert!((full_neg / a - 1.0).abs() < 0.03);
    }

    #[test]
    fn parabola_goes_through_its_points() {
        let c = quadratic_through([0.5, 1.0, 2.0], [1.0, 3.0, -1.0]);
        for (x, y) in [(0.5, 1.0), (1.0, 3.0), (2.0, -1.0)] {
            assert!((c[0] + c[1] * x + c[2] * x * x - y).abs() < 1e-12);
        }
    }
}
