//! The variables of the certified law (`law = 2`, docs/model.md#certified-bound): what the
//! network supplies per dimension (the floor of ρ, the faulty in-degree, the reconnections)
//! and the law's own parameters. They come last in the table, so that every variable the
//! other laws use keeps its value reference.

use std::array;

use fmi2_slave::Values;
use formation_control::perf::REINIT_FACTOR;

use crate::table::{Decl, Unit};
use crate::variables;

const M: Unit = Some("m");
const INF: f64 = f64::INFINITY;
/// The default of `cert_release_accel` (docs/decisions.md#certified-law-where-the-bound-lives-and-what-it-shares).
pub const CERT_RELEASE_ACCEL: f64 = 1.5;
/// `in_degree_<d>` before any connection delivers it: no faulty in-degree is negative.
pub(crate) const UNCONNECTED: f64 = -1.0;

variables! {
    /// The certified law's parameters.
    pub(crate) struct CertifiedParams() {
        width: parameter("cert_width", 0.1, None, 1e-6..=INF,
            "law = 2: width delta of the smooth maximum smax(rho(t), floor), relative to each bound's rho_inf (see the model docs: certified-bound)"),
        eps_margin: parameter("cert_eps_margin", 0.5, None, 0.0..=INF,
            "law = 2: margin m of the formation bound's floor, (1 + m) times the smallest rho_eps that keeps the formation error inside its boundary at the step's start (see the model docs: certified-bound)"),
        restart_factor: parameter("cert_restart_factor", REINIT_FACTOR, None, 1.0..=INF,
            "law = 2: at a reconnection rho restarts on the paper's curve from this factor times its widened value (see the model docs: certified-bound)"),
        eps_restart_factor: parameter("cert_eps_restart_factor", REINIT_FACTOR, None, 1.0..=INF,
            "law = 2: at a reconnection rho_eps restarts on the paper's curve from this factor times its widened value (see the model docs: certified-bound)"),
        predict: parameter_bool("cert_predict", true,
            "law = 2: while the agent hears nobody in a dimension, its observer predicts (drops the non-local terms [L^-1 xi_p]_i and [L^T w]_i, which carry other agents' errors) (see the model docs: certified-bound)"),
    }
}

/// What the network supplies the certified law in dimension `{dim}`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CertifiedInputs {
    rho_floor: fmi2_slave::Vr,
    in_degree: fmi2_slave::Vr,
    reconnects: fmi2_slave::Vr,
}

impl CertifiedInputs {
    fn declare(decl: &mut Decl<'_>) -> Self {
        Self {
            rho_floor: decl.input_start("rho_floor_{dim}", 0.0, M,
                "law = 2: floor of rho in {dim}, (1 + m)(d_i B_i + sum_j a_ij B_j + E_i) from the certified bounds (see the model docs: certified-bound)"),
            in_degree: decl.input_start("in_degree_{dim}", UNCONNECTED, None,
                "law = 2: faulty in-degree d_i^f in {dim}, pin included (0: cut off, the observer predicts; -1: not connected)"),
            reconnects: decl.input_start("reconnects_{dim}", 0.0, None,
                "law = 2: reconnections of the agent's in-links in {dim} so far; a rise restarts rho and rho_eps once"),
        }
    }
}

/// The certified law's variables in `D` dimensions.
#[derive(Clone, Debug)]
pub(crate) struct CertifiedVars<const D: usize> {
    pub(crate) params: CertifiedParams,
    dims: [CertifiedInputs; D],
    /// Restarts of ρ and ρε at reconnections, a local so that a run recording every
    /// output is unchanged.
    pub(crate) event_restarts: fmi2_slave::Vr,
    /// `cert_release_accel`, the release acceleration of the auxiliary system (declared
    /// last, so that every variable before it keeps its value reference).
    pub(crate) release_accel: fmi2_slave::Vr,
}

/// The certified law's inputs of one dimension at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CertifiedIn {
    pub(crate) rho_floor: f64,
    pub(crate) in_degree: f64,
    pub(crate) reconnects: f64,
}

impl<const D: usize> CertifiedVars<D> {
    pub(crate) fn declare(decl: &mut Decl<'_>, dims: [&str; D]) -> Self {
        let params = CertifiedParams::declare(decl);
        let dims = dims.map(|dim| CertifiedInputs::declare(&mut decl.with("dim", dim)));
        let event_restarts = decl.local(
            "event_restarts",
            None,
            "law = 2: restarts of rho and rho_eps at reconnections so far, one per reconnection instant (see the model docs: certified-bound)",
        );
        let release_accel = decl.parameter(
            "cert_release_accel",
            CERT_RELEASE_ACCEL,
            Some("m/s2"),
            0.0..=INF,
            "law = 2: release acceleration a_r of the auxiliary system: its bandwidth at q1 is min(omega_a, sqrt(8 a_r/|q1|)), so that it releases a large gap along the time-optimal braking curve of a_r instead of overshooting (0: omega_a throughout) (see the model docs: certified-bound)",
        );
        Self {
            params,
            dims,
            event_restarts,
            release_accel,
        }
    }

    /// The inputs of every dimension; an input no connection has set is an error that
    /// names the connection missing.
    pub(crate) fn inputs(&self, v: &Values, names: [&str; D]) -> Result<[CertifiedIn; D], String> {
        let r = &v.real;
        let ins: [CertifiedIn; D] = array::from_fn(|l| {
            let d = &self.dims[l];
            CertifiedIn {
                rho_floor: r[d.rho_floor],
                in_degree: r[d.in_degree],
                reconnects: r[d.reconnects],
            }
        });
        for (l, i) in ins.iter().enumerate() {
            let dim = names[l];
            if i.in_degree == UNCONNECTED {
                return Err(format!(
                    "law = 2 needs the network's certified bound, but in_degree_{dim} still has its start value -1: connect network.a<i>_in_degree_{dim}, a<i>_rho_floor_{dim} and a<i>_reconnects_{dim} to this agent's in_degree_{dim}, rho_floor_{dim} and reconnects_{dim}, from a network packed with [network.certified] (`orchestrator scenario` writes such scenarios; see the model docs: certified-bound)"
                ));
            }
            let usable = i.rho_floor >= 0.0
                && i.rho_floor.is_finite()
                && i.in_degree >= 0.0
                && i.reconnects.is_finite();
            if !usable {
                return Err(format!(
                    "law = 2: the network's inputs in {dim} are not usable (rho_floor_{dim} = {}, in_degree_{dim} = {}, reconnects_{dim} = {}): the floor must be finite and >= 0, the in-degree >= 0",
                    i.rho_floor, i.in_degree, i.reconnects
                ));
            }
        }
        Ok(ins)
    }
}
