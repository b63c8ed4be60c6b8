//! The COM lane's discrete loops around the [`super::plant::DiscretePlant`],
//! assembled into one state-space model `X' = A X + B w`, `s = C X + D w`.
//!
//! Per sample `k`, with the sensors ideal (the measured angles and currents
//! are the plant's at `t_k`), exactly as `ema_model::com` computes them:
//!
//! ```text
//! speed estimate  r = (θm − θm,prev)/Ts,  ŵ = ŵ₋ + α (r − ŵ₋),  α = 1 − e^{−2π fc Ts}   [A11]
//! position PI     ωdem = Kp eθ + Ki zθ,  zθ += Ts eθ,   eθ = −θo              (hold only)
//! speed PI        iq,spd = Kp eω + Ki zω, zω += Ts eω,  eω = ωdem − ŵ
//! SES             iq,SES = biquad(Δ) (Tustin, the lane's own coefficients)    (hold only)
//! current PIs     v = Kp e + Ki z, z += Ts e,  eq = iq,spd + iq,SES − iq,  ed = −id
//! ```
//!
//! (forward-Euler PIs, unsaturated: the operating points sit inside every
//! limit). A loop is *broken* at one signal: downstream of the break the
//! lane uses the input `w` instead, and the output `s` is the signal the
//! lane computed, so the loop transfer is `L(z) = −(C (zI − A)⁻¹ B + D)`.

use super::plant::{DiscretePlant, ID, IQ, THETA_M, THETA_O};
use ema_model::com::ses::Ses;
use ema_model::filters::Lowpass1;
use ema_model::params::{ModelParams, SesDeltaUnits};
use nalgebra::{DMatrix, DVector};

/// Where a loop is broken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Break {
    /// Position PI output `ωm,dem`.
    Position,
    /// Speed PI output `iq,spd`.
    Speed,
    /// SES output `iq,SES`.
    Ses,
    /// q-current PI output `vq_c`.
    CurrentQ,
}

impl Break {
    /// Every break point, in the order of the `hold` case's margins.
    pub const ALL: [Break; 4] = [Break::Position, Break::Speed, Break::Ses, Break::CurrentQ];

    /// Loop name used in the JSON.
    pub fn name(self) -> &'static str {
        match self {
            Break::Position => "position",
            Break::Speed => "speed",
            Break::Ses => "ses",
            Break::CurrentQ => "current_q",
        }
    }
}

/// Which loops are closed around the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Loops {
    /// Speed PI + current PIs (the speed-loop rig, no position loop, no SES).
    Speed,
    /// Position + speed + SES + current PIs (the twin's COM lane).
    Hold,
}

/// A discrete state-space model.
#[derive(Debug, Clone)]
pub struct StateSpace {
    /// `A` (n×n).
    pub a: DMatrix<f64>,
    /// `B` (n×1): the break input `w` (zero column when not broken).
    pub b: DVector<f64>,
    /// `C` (1×n) as a vector: the broken signal.
    pub c: DVector<f64>,
    /// `D`.
    pub d: f64,
    /// Load-torque input column (n): `Text` on the output [N·m].
    pub b_load: DVector<f64>,
    /// The translation mode `v` (`A v = v`: every angle turned together)
    /// when the model is invariant to it (the speed loop).
    pub rigid_mode: Option<DVector<f64>>,
}

/// A signal as a linear form over the state `X` and the break input `w`.
#[derive(Debug, Clone)]
struct Lin {
    x: DVector<f64>,
    w: f64,
}

impl Lin {
    fn zero(n: usize) -> Self {
        Self {
            x: DVector::zeros(n),
            w: 0.0,
        }
    }
    fn state(n: usize, i: usize) -> Self {
        let mut l = Self::zero(n);
        l.x[i] = 1.0;
        l
    }
    fn input(n: usize) -> Self {
        Self {
            x: DVector::zeros(n),
            w: 1.0,
        }
    }
    fn lin(&self, a: f64, other: &Lin, b: f64) -> Lin {
        Lin {
            x: &self.x * a + &other.x * b,
            w: self.w * a + other.w * b,
        }
    }
    fn scale(&self, a: f64) -> Lin {
        self.lin(a, self, 0.0)
    }
}

/// Discrete PI `u = Kp e + Ki z`, `z' = z + Ts e`: `(u, z')`.
fn pi(kp: f64, ki: f64, ts: f64, e: &Lin, z: &Lin) -> (Lin, Lin) {
    (e.lin(kp, z, ki), z.lin(1.0, e, ts))
}

/// Builds the closed loop for `loops` around `plant`, broken at `brk`.
///
/// Long because it writes the controller as the block diagram reads, one
/// loop after the other (position, speed, SES, the q and d current loops),
/// each signal a linear form of the state, and then fills the state matrix
/// from those forms; split, the forms would travel through many arguments
/// and the diagram would no longer be visible in one place.
pub fn assemble(
    p: &ModelParams,
    plant: &DiscretePlant,
    loops: Loops,
    brk: Option<Break>,
) -> StateSpace {
    let np = plant.phi.nrows();
    // Controller states after the plant's.
    let th_prev = np;
    let w_hat = np + 1;
    let z_w = np + 2;
    let z_d = np + 3;
    let z_q = np + 4;
    let (z_p, s1, s2) = (np + 5, np + 6, np + 7);
    let n = if loops == Loops::Hold { np + 8 } else { np + 5 };
    let c = &p.control;
    let ts = p.sim.ts;
    let st = |i| Lin::state(n, i);
    let mut out = Lin::zero(n);
    let mut cut = |which: Break, computed: Lin| -> Lin {
        if brk == Some(which) {
            out = computed;
            Lin::input(n)
        } else {
            computed
        }
    };

    // Speed estimate [A11].
    let alpha = Lowpass1::new(p.sensors.speed_filter_fc, ts).alpha();
    let raw = st(THETA_M).lin(1.0 / ts, &st(th_prev), -1.0 / ts);
    let w_new = st(w_hat).lin(1.0 - alpha, &raw, alpha);

    let mut next: Vec<(usize, Lin)> = vec![(th_prev, st(THETA_M)), (w_hat, w_new.clone())];
    let omega_dem = if loops == Loops::Hold {
        let e = st(THETA_O).scale(-1.0);
        let (u, z1) = pi(c.position.kp, c.position.ki, ts, &e, &st(z_p));
        next.push((z_p, z1));
        cut(Break::Position, u)
    } else {
        Lin::zero(n)
    };
    let e_w = omega_dem.lin(1.0, &w_new, -1.0);
    let (u_w, zw1) = pi(c.speed.kp, c.speed.ki, ts, &e_w, &st(z_w));
    next.push((z_w, zw1));
    let iq_spd = cut(Break::Speed, u_w);
    let iq_ses = if loops == Loops::Hold {
        let ses = Ses::new(&p.ses, p.drivetrain.tau_g, ts);
        let [b0, b1, b2, a1, a2] = ses.filter().coefficients();
        let tau = p.drivetrain.tau_g;
        let delta = match p.ses.delta_units {
            SesDeltaUnits::OutputRad => st(THETA_M).lin(1.0 / tau, &st(THETA_O), -1.0),
            SesDeltaUnits::MotorRad => st(THETA_M).lin(1.0, &st(THETA_O), -tau),
        };
        let on = if ses.enabled() { 1.0 } else { 0.0 };
        let y = delta.lin(b0 * on, &st(s1), 1.0);
        let s1n = delta.lin(b1 * on, &y, -a1).lin(1.0, &st(s2), 1.0);
        let s2n = delta.lin(b2 * on, &y, -a2);
        next.push((s1, s1n));
        next.push((s2, s2n));
        cut(Break::Ses, y)
    } else {
        Lin::zero(n)
    };
    let iq_ref = iq_spd.lin(1.0, &iq_ses, 1.0);
    let e_q = iq_ref.lin(1.0, &st(IQ), -1.0);
    let (u_q, zq1) = pi(c.current.kp, c.current.ki, ts, &e_q, &st(z_q));
    next.push((z_q, zq1));
    let vq = cut(Break::CurrentQ, u_q);
    let e_d = st(ID).scale(-1.0);
    let (vd, zd1) = pi(c.current.kp, c.current.ki, ts, &e_d, &st(z_d));
    next.push((z_d, zd1));

    let mut a = DMatrix::zeros(n, n);
    let mut b = DVector::zeros(n);
    let mut b_load = DVector::zeros(n);
    for i in 0..np {
        let mut row = Lin::zero(n);
        for j in 0..np {
            row.x[j] = plant.phi[(i, j)];
        }
        let row = row
            .lin(1.0, &vd, plant.gamma[(i, 0)])
            .lin(1.0, &vq, plant.gamma[(i, 1)]);
        a.row_mut(i).copy_from(&row.x.transpose());
        b[i] = row.w;
        b_load[i] = plant.gamma[(i, 2)];
    }
    for (i, row) in next {
        a.row_mut(i).copy_from(&row.x.transpose());
        b[i] = row.w;
    }
    let rigid_mode = (loops == Loops::Speed).then(|| {
        let mut v = DVector::zeros(n);
        let tau = p.drivetrain.tau_g;
        v[THETA_M] = tau;
        v[th_prev] = tau;
        if plant.contact {
            v[THETA_O] = 1.0;
        }
        v
    });
    StateSpace {
        a,
        b,
        c: out.x,
        d: out.w,
        b_load,
        rigid_mode,
    }
}
