//! The car's parameters by their docs/MODEL.md §5 names (paper Table 1), the
//! tire law, and the rules a parameter set must keep.

use sim_base::{check, ParamError};

/// The tire law (Integer parameter `tire_contact`, MODEL.md §11).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TireContact {
    /// F_t = k_tire v, as the paper prints it: the tire may pull
    Linear = 0,
    /// F_t = min(k_tire v, L0): the wheel leaves the road
    Unilateral = 1,
}

sim_base::int_enum!(TireContact, "tire_contact", "must be 0 (linear tire) or 1 (unilateral)", 0 => Linear, 1 => Unilateral);

/// Car parameters by their MODEL.md §5 names (paper Table 1).
#[derive(Debug, Clone, PartialEq)]
pub struct CarParams {
    pub m_s: f64,
    pub i_phi: f64,
    pub i_theta: f64,
    pub m_u_front: f64,
    pub m_u_rear: f64,
    pub k_lin_front: f64,
    pub k_lin_rear: f64,
    pub k_nl_front: f64,
    pub k_nl_rear: f64,
    pub c_lin_front: f64,
    pub c_lin_rear: f64,
    pub c_nl_front: f64,
    pub c_nl_rear: f64,
    pub c_asym_front: f64,
    pub c_asym_rear: f64,
    pub k_tire_front: f64,
    pub k_tire_rear: f64,
    pub a: f64,
    pub b: f64,
    pub s: f64,
    pub k_bar_ref: f64,
    pub sigma: f64,
    /// the tire law (MODEL.md §11)
    pub tire_contact: TireContact,
    /// gravity, for the static wheel loads (MODEL.md §11)
    pub g: f64,
}

impl Default for CarParams {
    /// Paper Table 1 / MODEL.md §5.
    fn default() -> Self {
        CarParams {
            m_s: 1500.0,
            i_phi: 460.0,
            i_theta: 2160.0,
            m_u_front: 40.0,
            m_u_rear: 40.0,
            k_lin_front: 23500.0,
            k_lin_rear: 23800.0,
            k_nl_front: 2.35e6,
            k_nl_rear: 2.38e6,
            c_lin_front: 700.0,
            c_lin_rear: 700.0,
            c_nl_front: 400.0,
            c_nl_rear: 400.0,
            c_asym_front: 200.0,
            c_asym_rear: 200.0,
            k_tire_front: 190000.0,
            k_tire_rear: 190000.0,
            a: 1.4,
            b: 1.7,
            s: 3.0,
            k_bar_ref: 245000.0,
            sigma: 1.0,
            tire_contact: TireContact::Linear,
            g: 9.81,
        }
    }
}

impl CarParams {
    /// k_bar = sigma * k_bar_ref (paper Eq. 8/9), the torsional rate of the bar.
    pub fn k_bar(&self) -> f64 {
        self.sigma * self.k_bar_ref
    }

    /// The static wheel loads L0_j (N), fl, fr, rl, rr (MODEL.md §11): the
    /// axle's share of the body weight, halved, plus the wheel's weight.
    pub fn static_loads(&self) -> [f64; 4] {
        let ab = 2.0 * (self.a + self.b);
        let front = self.g * (self.m_s * self.b / ab + self.m_u_front);
        let rear = self.g * (self.m_s * self.a / ab + self.m_u_rear);
        [front, front, rear, rear]
    }

    /// Physical ranges. The damper is monotone in u-dot (so the motion is
    /// unique) only while c_lin > |c_asym| (MODEL.md §2).
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive = [
            ("m_s", self.m_s),
            ("I_phi", self.i_phi),
            ("I_theta", self.i_theta),
            ("m_u_front", self.m_u_front),
            ("m_u_rear", self.m_u_rear),
            ("a", self.a),
            ("b", self.b),
            ("s", self.s),
            ("g", self.g),
        ];
        for (name, v) in positive {
            check(name, v, v > 0.0, "must be finite and > 0")?;
        }
        let non_negative = [
            ("k_lin_front", self.k_lin_front),
            ("k_lin_rear", self.k_lin_rear),
            ("k_nl_front", self.k_nl_front),
            ("k_nl_rear", self.k_nl_rear),
            ("c_nl_front", self.c_nl_front),
            ("c_nl_rear", self.c_nl_rear),
            ("k_tire_front", self.k_tire_front),
            ("k_tire_rear", self.k_tire_rear),
            ("k_bar_ref", self.k_bar_ref),
            ("sigma", self.sigma),
        ];
        for (name, v) in non_negative {
            check(name, v, v >= 0.0, "must be finite and >= 0")?;
        }
        for (name, c_lin, c_asym) in [
            ("c_asym_front", self.c_lin_front, self.c_asym_front),
            ("c_asym_rear", self.c_lin_rear, self.c_asym_rear),
        ] {
            let lin = if name.ends_with("front") {
                "c_lin_front"
            } else {
                "c_lin_rear"
            };
            check(lin, c_lin, c_lin > 0.0, "must be finite and > 0")?;
            check(
                name,
                c_asym,
                c_asym.abs() < c_lin,
                format!("must satisfy |{name}| < {lin} = {c_lin:?} (monotone damper, docs/MODEL.md section 2)"),
            )?;
        }
        Ok(())
    }
}
