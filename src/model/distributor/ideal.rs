//! Passive distributor, ideal form: the three switches of the thesis' Simulink model
//! (section 2.4, Fig. 2.7), driven by the sign of the eccentricity E.
//!
//! E > 0: the pump takes in on side A and delivers on side B; the distributor connects
//! Rp -> pump side A, pump side B -> cylinder chamber B, cylinder chamber A -> Ratm.
//! E < 0: the mirror image (cylinder chamber A fed, B vented). E = 0: the distributor is
//! closed and both cylinder chambers are blocked (2.2, Fig. 2.3).

use serde::{Deserialize, Serialize};

/// Which cylinder chamber the pump feeds; the other one vents to Ratm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Connection {
    FeedA,
    Closed,
    FeedB,
}

impl Connection {
    /// Ideal switching by sign(E).
    #[inline]
    pub fn from_eccentricity(e: f64) -> Self {
        if e < 0.0 {
            Connection::FeedA
        } else if e > 0.0 {
            Connection::FeedB
        } else {
            Connection::Closed
        }
    }

    /// Position of the distributor in -1..1 (-1: chamber A fed, +1: chamber B fed).
    pub fn position(self) -> f64 {
        match self {
            Connection::FeedA => -1.0,
            Connection::Closed => 0.0,
            Connection::FeedB => 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switches_by_the_sign_of_e_as_fig_2_3() {
        assert_eq!(Connection::from_eccentricity(-1e-6), Connection::FeedA);
        assert_eq!(Connection::from_eccentricity(0.0), Connection::Closed);
        assert_eq!(Connection::from_eccentricity(1e-6), Connection::FeedB);
        assert_eq!(Connection::FeedA.position(), -1.0);
    }
}
