//! One agent of the formation as an FMI model, for any [`Plant`]: the plant's states, then
//! per dimension the channel's [ζp, ζv, ᾱ1, ᾱ2, q1, q2], integrated together with
//! fixed-step RK4, the network inputs held over the communication step.

use std::array;
use std::fmt::Debug;
use std::marker::PhantomData;
use std::path::Path;
use std::sync::Arc;

use fmi2_slave::{Ctx, Model, ModelDescription, ModelInfo, Values, VarTable};
use formation_control::certified::Widening;
use formation_control::channel::{
    channel_derivative, channel_drive_with, channel_eval_driven, CertifiedLaw, ChannelDrive, ChannelInputs,
    ChannelState, ConstantGainLaw, Law, LawKind, PaperLaw,
};
use formation_control::integrate::{rk4_step, substeps};
use formation_control::observer::ReferenceMode;
use formation_control::perf::REINIT_FACTOR;
use formation_control::trajectory::Offset;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::certified::{CertifiedIn, CertifiedVars};
use crate::controller::{AgentDefaults, ControllerParams, ControllerVars, Steering};
use crate::table::Decl;

/// A vehicle of the formation: what a UAV and a UGV differ in. `D` is the number of
/// dimensions the controller steers; the observer and controller of each are the agent's.
/// A value of the type is the plant with the parameter values of one call.
pub trait Plant<const D: usize>: Clone + Debug + 'static {
    /// The model identifier, also the name of the shared library.
    const MODEL_IDENTIFIER: &'static str;
    /// The model's description in modelDescription.xml.
    const DESCRIPTION: &'static str;
    /// The dimensions, as the suffixes of the per-dimension variables.
    const DIMS: [&'static str; D];
    /// The plant's part of documentation/index.html.
    const DOC_HTML: &'static str;

    /// The plant's states, at the front of the agent's state vector.
    type State: PlantState;
    /// Value references of the plant's own variables.
    type Vars: Debug + 'static;
    /// What drives the plant besides the realised u (thrust and torques, wheel torques).
    type Controls: Copy;
    /// The trigonometry of the plant's attitude at one state (the UAV's R(φ, θ, ψ), the
    /// UGV's R(θ)), which the velocity, the actuation and the derivative all read: taken
    /// once per stage by [`Plant::pose`] and handed to each.
    type Pose: Copy;

    /// The controller start values that belong to this kind of agent.
    fn defaults() -> AgentDefaults<D>;
    /// Declares the plant's variables, after the controller's.
    fn declare(decl: &mut Decl<'_>) -> Self::Vars;
    /// The plant with the current parameter values.
    fn read(vars: &Self::Vars, r: &[f64]) -> Self;
    /// The state the run starts from, from the initial-state parameters.
    fn initial_state(vars: &Self::Vars, r: &[f64]) -> Self::State;
    /// Position of the point the controller steers.
    fn position(x: &Self::State) -> [f64; D];
    /// The attitude's trigonometry at `x`.
    fn pose(x: &Self::State) -> Self::Pose;
    /// Velocity of the point the controller steers.
    fn velocity(&self, x: &Self::State, pose: &Self::Pose) -> [f64; D];
    /// The realised u for the virtual control v, and the controls that realise it
    /// (docs/model.md#plants-and-saturation).
    fn actuate(&self, x: &Self::State, pose: &Self::Pose, v: [f64; D]) -> ([f64; D], Self::Controls);
    /// The controls the plant receives inside an actuator fault window: κ·c + b per channel,
    /// b the plant's `act_bias_*` parameters (docs/model.md#actuator-faults).
    fn faulted(&self, controls: &Self::Controls, kappa: f64) -> Self::Controls;
    /// ẋ of the plant under `controls`.
    fn derivative(&self, x: &Self::State, pose: &Self::Pose, controls: &Self::Controls) -> Self::State;
    /// Writes the plant's own outputs: the controls commanded and those applied (they differ
    /// inside an actuator fault window).
    fn write_outputs(
        vars: &Self::Vars,
        x: &Self::State,
        commanded: &Self::Controls,
        applied: &Self::Controls,
        r: &mut [f64],
    );
}

/// A plant's state vector: `[f64; M]`.
pub trait PlantState: Copy {
    const LEN: usize;
    /// The first `LEN` entries of `x`.
    fn from_front(x: &[f64]) -> Self;
    fn as_slice(&self) -> &[f64];
}

impl<const M: usize> PlantState for [f64; M] {
    const LEN: usize = M;

    fn from_front(x: &[f64]) -> Self {
        *x.first_chunk()
            .expect("the agent's state starts with the plant's")
    }

    fn as_slice(&self) -> &[f64] {
        self
    }
}

/// Length of the state of an agent with plant `P` in `D` dimensions: the `N` of
/// [`AgentModel`].
pub const fn state_len<P: Plant<D>, const D: usize>() -> usize {
    P::State::LEN + D * ChannelState::LEN
}

/// The value references of an agent: the observer's and the controller's, then the plant's.
#[derive(Debug)]
pub struct AgentVars<P: Plant<D>, const D: usize> {
    controller: ControllerVars<D>,
    plant: P::Vars,
    certified: CertifiedVars<D>,
    /// Some parameter is tunable, so that a value read at initialization can change while
    /// stepping: the parameters are then read at every step ([`AgentModel::params`]).
    tunable: bool,
}

/// One agent's dynamic state, what an FMU state snapshot holds. `N` is
/// [`state_len::<P, D>()`](state_len).
#[derive(Clone, Debug, Serialize, Deserialize)]
// serde implements the arrays of each length up to 32 separately, not for every N.
#[serde(bound(serialize = "[f64; N]: Serialize", deserialize = "[f64; N]: Deserialize<'de>"))]
pub struct AgentModel<P, const D: usize, const N: usize> {
    x: [f64; N],
    mode: ReferenceMode,
    clamps: u64,
    /// The run's start time t0, which sets the performance functions' clock
    /// (docs/decisions.md#start-before-t_s).
    t0: f64,
    /// The re-initialised bounds (docs/model.md#rho-re-initialisation), and the restarts
    /// of the certified law (docs/model.md#certified-bound).
    reinit: Reinit,
    /// What the certified law has seen of the reconnections (docs/model.md#certified-bound).
    #[serde(default)]
    events: Events,
    /// The parameters as read at initialization, before the restarts' clock shifts: without
    /// a tunable parameter no value they are read from can change until the next
    /// initialization, reset or restored state (which restores this copy with the values),
    /// so a step copies them instead of reading some forty values and building the
    /// channels' gains again. Not serialised: a deserialised state reads them at its first
    /// step.
    ///
    /// Boxed: an instance keeps a fresh model beside its own (`fmi2Reset`), and a state
    /// taken before initialization holds none, so the ~1 kB is paid once per agent.
    #[serde(skip)]
    params: Option<Box<Params<P, D>>>,
    #[serde(skip)]
    plant: PhantomData<P>,
}

/// What the remedy `rho_reinit` has done so far (docs/model.md#rho-re-initialisation): the
/// clocks of the restarted bounds (`None`: never restarted, the parameters' clock) and the
/// number of restarts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
struct Reinit {
    /// `clock_shift` of ρ after its last restart.
    rho_shift: Option<f64>,
    /// `clock_shift` of ρε after its last restart.
    rho_eps_shift: Option<f64>,
    /// Restarts of ρ.
    rho_count: u64,
    /// Restarts of ρε.
    rho_eps_count: u64,
}

/// The certified law's memory (docs/model.md#certified-bound): the reconnection counts
/// last seen per dimension and the restarts they caused.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
struct Events {
    /// `reconnects_<d>` at the last step, per dimension (empty before the first).
    seen: Vec<f64>,
    /// Event restarts of ρ and ρε (one per reconnection instant).
    restarts: u64,
}

/// The certified law's parameters of one step (docs/model.md#certified-bound).
#[derive(Clone, Copy, Debug)]
struct CertifiedShape {
    width: f64,
    eps_margin: f64,
    restart_factor: f64,
    eps_restart_factor: f64,
    predict: bool,
}

/// The variable table and its value references; the same function feeds the binary and the
/// packager, so modelDescription.xml cannot drift from the code.
pub fn describe<P: Plant<D>, const D: usize>() -> (ModelDescription, AgentVars<P, D>) {
    let mut table = VarTable::new();
    let mut decl = Decl::new(&mut table);
    let mut vars = AgentVars {
        controller: ControllerVars::declare(&mut decl, P::DIMS, &P::defaults()),
        plant: P::declare(&mut decl),
        certified: CertifiedVars::declare(&mut decl, P::DIMS),
        tunable: false,
    };
    let info = ModelInfo {
        model_name: P::MODEL_IDENTIFIER.into(),
        model_identifier: P::MODEL_IDENTIFIER,
        description: P::DESCRIPTION.into(),
        // The workspace's version, which every crate shares.
        version: env!("CARGO_PKG_VERSION"),
    };
    // The paper's run: 40 s from t_s = 1 ms (docs/decisions.md), steps of 1 ms.
    let experiment = Some((0.001, 40.0, 0.001));
    vars.tunable = table
        .vars()
        .iter()
        .any(|v| v.variability == fmi2_slave::Variability::Tunable);
    (ModelDescription::new(info, table, experiment), vars)
}

/// Body of documentation/index.html: the plant's part, then the observer and controller.
pub fn documentation<P: Plant<D>, const D: usize>() -> String {
    format!("{}{}", P::DOC_HTML, include_str!("doc.html"))
}

/// The parameter values of one call.
#[derive(Clone, Debug)]
struct Params<P, const D: usize> {
    controller: ControllerParams<D>,
    plant: P,
}

impl<P: Plant<D>, const D: usize> Params<P, D> {
    /// The parameters as the values hold them, the bounds on their own clocks.
    fn read(vars: &AgentVars<P, D>, v: &Values, mode: ReferenceMode, t0: f64) -> Self {
        let mut p = Self {
            controller: vars.controller.params(v, mode, t0),
            plant: P::read(&vars.plant, &v.real),
        };
        // The certified law releases its auxiliary system along a braking curve
        // (docs/model.md#certified-bound).
        if p.controller.channels[0].law == Law::Certified {
            for ch in &mut p.controller.channels {
                ch.release_accel = v.real[vars.certified.release_accel];
            }
        }
        p
    }

    /// The bounds' clocks after the restarts so far (none: the parameters' clocks, untouched).
    fn restart_clocks(&mut self, reinit: &Reinit) {
        for ch in &mut self.controller.channels {
            if let Some(shift) = reinit.rho_shift {
                ch.perf.clock_shift = shift;
            }
            if let Some(shift) = reinit.rho_eps_shift {
                ch.perf_eps.clock_shift = shift;
            }
        }
    }
}

/// Where the channel states of dimension `l` start in the agent's state.
const fn channel_offset<P: Plant<D>, const D: usize>(l: usize) -> usize {
    P::State::LEN + l * ChannelState::LEN
}

/// The channel states of every dimension inside the agent's state `x`.
fn channel_states<P: Plant<D>, const D: usize>(x: &[f64]) -> [ChannelState; D] {
    array::from_fn(|l| {
        let o = channel_offset::<P, D>(l);
        ChannelState::from_array(x[o..o + ChannelState::LEN].try_into().expect("in the state"))
    })
}

/// What the agent's right-hand side reads that depends on the time alone (the inputs are
/// held over the communication step), not on the state: the formation offset h and each
/// dimension's ρ, ρε and eq. (alpha) ([`ChannelDrive`]). An RK4 step needs it at three
/// instants for its four stages, and the outputs at the end of the step once more; each
/// evaluation costs sines, cosines and atanh that the state does not change
/// ([`DriveMemo`] keeps the last one).
#[derive(Clone, Copy, Debug)]
struct Drive<const D: usize> {
    h: Offset,
    channels: [ChannelDrive; D],
}

/// Writes the drive at time t, the branches of `branch_t` (docs/model.md#performance-functions),
/// under the law `L` into `out` (in place: it is some 50 numbers).
fn drive_into<P: Plant<D>, L: LawKind, const D: usize>(
    out: &mut Drive<D>,
    p: &Params<P, D>,
    w: &Widening,
    inputs: &[ChannelInputs; D],
    t: f64,
    branch_t: f64,
) {
    let chs = &p.controller.channels;
    // The dimensions share ρ and ρε (one set of parameters, one restart for all): their
    // bounds are evaluated once, unless a dimension's differ after all.
    let first = L::bounds(&chs[0], w, t, branch_t);
    for ((o, ch), inp) in out.channels.iter_mut().zip(chs).zip(inputs) {
        let (perf, perf_eps) = if ch.perf == chs[0].perf && ch.perf_eps == chs[0].perf_eps {
            first
        } else {
            L::bounds(ch, w, t, branch_t)
        };
        *o = channel_drive_with::<L>(ch, &inp.net, perf, perf_eps);
    }
    out.h = p.controller.offset.eval(t);
}

/// The last [`Drive`] and the instant it is of: the second and third RK4 stages share
/// t + h/2, and the outputs at the end of a step the time t + h of its last stage. The
/// instant is t and the branches of ρ and ρε that `branch_t` picks (all that the drive
/// reads of it): the outputs evaluate at t + h on the branch of t + h, the last stage on
/// that of the step's midpoint, the same one unless T lies between. A memo belongs to one
/// set of parameters, inputs and widening: those of one step.
struct DriveMemo<const D: usize> {
    /// The bits of t and the `branch_t` of `drive`; `None` before the first.
    at: Option<(u64, f64)>,
    drive: Drive<D>,
}

impl<const D: usize> DriveMemo<D> {
    fn new() -> Self {
        Self {
            at: None,
            drive: Drive {
                h: Offset::default(),
                channels: [ChannelDrive::default(); D],
            },
        }
    }

    /// The drive at (t, `branch_t`) under the law `L`: the last one if it is of the same
    /// instant, else computed.
    #[inline(always)]
    fn get<P: Plant<D>, L: LawKind>(
        &mut self,
        p: &Params<P, D>,
        w: &Widening,
        inputs: &[ChannelInputs; D],
        t: f64,
        branch_t: f64,
    ) -> &Drive<D> {
        let hit = match self.at {
            Some((tb, b)) if tb == t.to_bits() => {
                b.to_bits() == branch_t.to_bits() || same_branches(p, b, branch_t)
            }
            _ => false,
        };
        if !hit {
            drive_into::<P, L, D>(&mut self.drive, p, w, inputs, t, branch_t);
            self.at = Some((t.to_bits(), branch_t));
        }
        &self.drive
    }
}

/// `a` and `b` pick the same branches of every dimension's ρ and ρε.
fn same_branches<P: Plant<D>, const D: usize>(p: &Params<P, D>, a: f64, b: f64) -> bool {
    p.controller.channels.iter().all(|c| {
        c.perf.in_csc_branch(a) == c.perf.in_csc_branch(b)
            && c.perf_eps.in_csc_branch(a) == c.perf_eps.in_csc_branch(b)
    })
}

/// What a step hands the outputs at its end ([`AgentModel::write_outputs`]).
struct StepEnd<'a, const D: usize> {
    /// The inputs the step read from the variables.
    read: &'a [ChannelInputs; D],
    /// The inputs it integrated with (the certified law cuts some off).
    integrated: &'a [ChannelInputs; D],
    /// The drives of its last instant.
    memo: &'a mut DriveMemo<D>,
}

/// `a` and `b` are the same inputs bit for bit (a drive computed from one serves the other).
fn same_inputs<const D: usize>(a: &[ChannelInputs; D], b: &[ChannelInputs; D]) -> bool {
    let bits = |i: &ChannelInputs| {
        [
            i.net.xi_p,
            i.net.xi_v,
            i.net.linv_xi,
            i.net.lt_w,
            i.leader.p,
            i.leader.v,
            i.leader.a,
        ]
        .map(f64::to_bits)
    };
    a.iter().zip(b).all(|(a, b)| bits(a) == bits(b))
}

/// What the controller and the plant make of the state `x` under the drive of its instant:
/// the steering, the controls commanded and the controls applied (`FAULT`: inside the
/// actuator fault window, which [`rhs_of`] decides from the window at `branch_t`,
/// docs/model.md#actuator-faults); and the plant's pose, for its derivative.
#[inline(always)]
fn steer<P: Plant<D>, L: LawKind, const FAULT: bool, const D: usize>(
    p: &Params<P, D>,
    inputs: &[ChannelInputs; D],
    drive: &Drive<D>,
    x: &[f64],
) -> (Steering<D>, P::Controls, P::Controls, P::Pose) {
    let h = &drive.h;
    let plant = P::State::from_front(x);
    let pose = P::pose(&plant);
    let pos = P::position(&plant);
    let vel = p.plant.velocity(&plant, &pose);
    let xc = channel_states::<P, D>(x);
    let channels = array::from_fn(|l| {
        channel_eval_driven::<L>(
            &p.controller.channels[l],
            &drive.channels[l],
            &xc[l],
            &inputs[l],
            pos[l],
            vel[l],
            h.h_p[l],
            h.h_v[l],
            h.h_a[l],
        )
    });
    let v = channels.map(|c| c.vppb.v);
    let (u, controls) = p.plant.actuate(&plant, &pose, v);
    // The controller's u (and so Δu) is the commanded one: it does not know the fault.
    // FAULT is decided by the caller, per RK4 step, from the window: no branch on it in
    // the stages.
    let applied = if FAULT {
        p.plant.faulted(&controls, p.controller.fault.kappa)
    } else {
        controls
    };
    let s = Steering {
        pos,
        vel,
        channels,
        u,
    };
    (s, controls, applied, pose)
}

/// ẋ of the whole agent at x under the drive of its instant into `dx`.
#[inline(always)]
fn rhs<P: Plant<D>, L: LawKind, const FAULT: bool, const D: usize>(
    p: &Params<P, D>,
    inputs: &[ChannelInputs; D],
    drive: &Drive<D>,
    x: &[f64],
    dx: &mut [f64],
) {
    let (s, _, applied, pose) = steer::<P, L, FAULT, D>(p, inputs, drive, x);
    let plant = P::State::from_front(x);
    let (dx_plant, dx_channels) = dx.split_at_mut(P::State::LEN);
    dx_plant.copy_from_slice(p.plant.derivative(&plant, &pose, &applied).as_slice());
    let xc = channel_states::<P, D>(x);
    let per_channel = dx_channels.chunks_exact_mut(ChannelState::LEN);
    for ((((dxl, ch), xl), c), u) in per_channel
        .zip(&p.controller.channels)
        .zip(&xc)
        .zip(&s.channels)
        .zip(s.u)
    {
        // The auxiliary system is driven by Δu = u − v (docs/model.md#formation-controller).
        let d = channel_derivative(ch, xl, c, u - c.vppb.v);
        dxl.copy_from_slice(&d.to_array());
    }
}

/// [`rhs`] under the law `L` and the actuator fault window at `branch_t`.
#[inline(always)]
fn rhs_of<P: Plant<D>, L: LawKind, const D: usize>(
    p: &Params<P, D>,
    inputs: &[ChannelInputs; D],
    drive: &Drive<D>,
    branch_t: f64,
    x: &[f64],
    dx: &mut [f64],
) {
    if p.controller.fault.active(branch_t) {
        rhs::<P, L, true, D>(p, inputs, drive, x, dx)
    } else {
        rhs::<P, L, false, D>(p, inputs, drive, x, dx)
    }
}

/// [`steer`] under the agent's law at (t, `branch_t`), for the evaluations outside the
/// integration loop (the outputs, the remedy's and the certified law's checks), with the
/// drive of that instant, taken from `memo` when it holds it and left there.
#[allow(clippy::too_many_arguments)]
fn steer_any<P: Plant<D>, const D: usize>(
    p: &Params<P, D>,
    w: &Widening,
    inputs: &[ChannelInputs; D],
    memo: &mut DriveMemo<D>,
    t: f64,
    branch_t: f64,
    x: &[f64],
) -> (Steering<D>, P::Controls, P::Controls) {
    #[allow(clippy::too_many_arguments)]
    fn of<P: Plant<D>, L: LawKind, const D: usize>(
        p: &Params<P, D>,
        w: &Widening,
        inputs: &[ChannelInputs; D],
        memo: &mut DriveMemo<D>,
        t: f64,
        branch_t: f64,
        x: &[f64],
    ) -> (Steering<D>, P::Controls, P::Controls) {
        let d = memo.get::<P, L>(p, w, inputs, t, branch_t);
        let (s, controls, applied, _) = if p.controller.fault.active(branch_t) {
            steer::<P, L, true, D>(p, inputs, d, x)
        } else {
            steer::<P, L, false, D>(p, inputs, d, x)
        };
        (s, controls, applied)
    }
    match p.controller.channels[0].law {
        Law::PrescribedPerformance => of::<P, PaperLaw, D>(p, w, inputs, memo, t, branch_t, x),
        Law::ConstantGain => of::<P, ConstantGainLaw, D>(p, w, inputs, memo, t, branch_t, x),
        Law::Certified => of::<P, CertifiedLaw, D>(p, w, inputs, memo, t, branch_t, x),
    }
}

/// Most RK4 steps one `fmi2DoStep` may take: a communication step that would need more
/// is refused rather than left to run for hours.
const MAX_INTERNAL_STEPS: usize = 10_000_000;

/// Integrates `x` over the communication step [t, t + h] with the inputs held: equal RK4
/// steps of at most `max_internal_step` (docs/model.md#plants-and-saturation), each
/// evaluating piecewise signals on the branch of its midpoint
/// (docs/model.md#performance-functions). `f(t, branch_t, x, dx)` is the right-hand side.
fn integrate<const N: usize>(
    x: &mut [f64; N],
    t: f64,
    h: f64,
    max_internal_step: f64,
    mut f: impl FnMut(f64, f64, &[f64; N], &mut [f64; N]),
) -> Result<(), String> {
    let (n, dt) = substeps(h, max_internal_step);
    if n > MAX_INTERNAL_STEPS {
        return Err(format!(
            "a communication step of {h} s needs {n} internal steps of at most max_internal_step = {max_internal_step} s (limit {MAX_INTERNAL_STEPS}); use a smaller step or a larger max_internal_step"
        ));
    }
    for k in 0..n {
        let ts = t + k as f64 * dt;
        let branch_t = ts + 0.5 * dt;
        rk4_step(x, ts, dt, |tt, xx, dx| f(tt, branch_t, xx, dx));
    }
    Ok(())
}

impl<P: Plant<D>, const D: usize, const N: usize> AgentModel<P, D, N> {
    /// The parameters of this call, with the restarts' clock shifts: the copy kept since
    /// initialization (the field of the same name), taken out of the model for the call and
    /// put back by [`AgentModel::keep_params`], so that a step borrows it instead of copying
    /// about a kilobyte. It is read first when there is none or when a tunable parameter
    /// could have changed. The kept copy holds the shifts of the restarts so far: applying
    /// them again is idempotent, and a restart during the step applies its own to the copy.
    fn take_params(&mut self, vars: &AgentVars<P, D>, v: &Values) -> Box<Params<P, D>> {
        let mut p = match self.params.take() {
            Some(p) if !vars.tunable => p,
            kept => {
                let read = Params::read(vars, v, self.mode, self.t0);
                match kept {
                    Some(mut p) => {
                        *p = read;
                        p
                    }
                    None => Box::new(read),
                }
            }
        };
        p.restart_clocks(&self.reinit);
        p
    }

    /// One step with the parameters `p` ([`AgentModel::take_params`]).
    fn step_with(
        &mut self,
        p: &mut Params<P, D>,
        vars: &AgentVars<P, D>,
        v: &mut Values,
        ctx: &mut Ctx,
        t: f64,
        h: f64,
    ) -> Result<(), String> {
        let read = vars.controller.inputs(&v.real);
        let mut inputs = read;
        if p.controller.rho_reinit {
            self.reinit_bounds(p, &inputs, ctx, t, h);
        }
        let mut widening = Widening::NONE;
        if p.controller.channels[0].law == Law::Certified {
            let cert = vars.certified.inputs(v, P::DIMS)?;
            let cp = &vars.certified.params;
            let shape = CertifiedShape {
                width: v.real[cp.width],
                eps_margin: v.real[cp.eps_margin],
                restart_factor: v.real[cp.restart_factor],
                eps_restart_factor: v.real[cp.eps_restart_factor],
                predict: v.boolean[cp.predict],
            };
            widening = self.certify(p, &cert, &mut inputs, t, shape);
        }
        let p: &Params<P, D> = p;
        // One loop per law, each without a branch on the law in its stages. The drive of an
        // instant is computed once for the stages at it and the outputs ([`DriveMemo`]).
        let max_step = p.controller.max_internal_step;
        let mut memo = DriveMemo::new();
        match p.controller.channels[0].law {
            Law::PrescribedPerformance => integrate(&mut self.x, t, h, max_step, |tt, branch_t, xx, dx| {
                let d = memo.get::<P, PaperLaw>(p, &widening, &inputs, tt, branch_t);
                rhs_of::<P, PaperLaw, D>(p, &inputs, d, branch_t, xx, dx);
            }),
            Law::ConstantGain => integrate(&mut self.x, t, h, max_step, |tt, branch_t, xx, dx| {
                let d = memo.get::<P, ConstantGainLaw>(p, &widening, &inputs, tt, branch_t);
                rhs_of::<P, ConstantGainLaw, D>(p, &inputs, d, branch_t, xx, dx);
            }),
            Law::Certified => integrate(&mut self.x, t, h, max_step, |tt, branch_t, xx, dx| {
                let d = memo.get::<P, CertifiedLaw>(p, &widening, &inputs, tt, branch_t);
                rhs_of::<P, CertifiedLaw, D>(p, &inputs, d, branch_t, xx, dx);
            }),
        }?;
        let end = StepEnd {
            read: &read,
            integrated: &inputs,
            memo: &mut memo,
        };
        self.write_outputs(vars, p, &widening, v, ctx, t + h, Some(end));
        Ok(())
    }

    /// Puts back what [`AgentModel::take_params`] took.
    fn keep_params(&mut self, p: Box<Params<P, D>>) {
        self.params = Some(p);
    }

    /// Writes every output at time t from the state and the held inputs. `step` is what
    /// the step that ends at t has: the inputs it read (still those of `v`: nothing writes
    /// them during a step), the inputs it integrated with and its drive memo, whose last
    /// drive serves the outputs when the two agree.
    #[allow(clippy::too_many_arguments)]
    fn write_outputs(
        &mut self,
        vars: &AgentVars<P, D>,
        p: &Params<P, D>,
        w: &Widening,
        v: &mut Values,
        ctx: &mut Ctx,
        t: f64,
        step: Option<StepEnd<'_, D>>,
    ) {
        let mut fresh;
        let (inputs, memo) = match step {
            Some(StepEnd {
                read,
                integrated,
                memo,
            }) if same_inputs(read, integrated) => (*read, memo),
            Some(StepEnd { read, .. }) => {
                fresh = DriveMemo::new();
                (*read, &mut fresh)
            }
            None => {
                fresh = DriveMemo::new();
                (vars.controller.inputs(&v.real), &mut fresh)
            }
        };
        let (s, controls, applied) = steer_any(p, w, &inputs, memo, t, t, &self.x);
        let drive = &memo.drive;
        if s.channels.iter().any(|c| c.obs.clamped) {
            if self.clamps == 0 {
                ctx.warning(match p.controller.channels[0].law {
                    Law::PrescribedPerformance => format!(
                        "t = {t}: |xi_p/rho| >= 1, prescribed performance of the observer lost; clamped to keep going (reported once)"
                    ),
                    Law::ConstantGain => format!(
                        "t = {t}: |xi_p/rho| >= 1, the observer error left the paper's envelope rho, which the constant-gain law (law = 1) does not use; counted in observer_clamps (reported once)"
                    ),
                    Law::Certified => format!(
                        "t = {t}: |xi_p/rho| >= 1 under the certified law (law = 2): the declared leader or link bounds do not hold; clamped to keep going, counted in observer_clamps (reported once)"
                    ),
                });
            }
            self.clamps += 1;
        }
        let r = &mut v.real;
        let states = channel_states::<P, D>(&self.x);
        vars.controller
            .write_outputs(r, &p.controller, &drive.h, &drive.channels, &states, &s);
        P::write_outputs(
            &vars.plant,
            &P::State::from_front(&self.x),
            &controls,
            &applied,
            r,
        );
        r[vars.controller.outputs.observer_clamps] = self.clamps as f64;
        let locals = &vars.controller.locals;
        r[locals.rho_reinits] = self.reinit.rho_count as f64;
        r[locals.rho_eps_reinits] = self.reinit.rho_eps_count as f64;
        r[vars.certified.event_restarts] = self.events.restarts as f64;
    }

    /// The certified law before the step [t, t + h] (docs/model.md#certified-bound): the
    /// floors of ρ (the network's, the largest over the dimensions, which share ρ) and of
    /// ρε (from the formation error now), one restart of both on the paper's curve from
    /// their widened values when a reconnection has happened since the last step, and a
    /// pure predictor in each dimension the agent hears nobody in.
    fn certify(
        &mut self,
        p: &mut Params<P, D>,
        cert: &[CertifiedIn; D],
        inputs: &mut [ChannelInputs; D],
        t: f64,
        shape: CertifiedShape,
    ) -> Widening {
        let CertifiedShape {
            width,
            eps_margin,
            restart_factor,
            eps_restart_factor,
            predict,
        } = shape;
        let mut w = Widening {
            rho_floor: cert.iter().fold(0.0f64, |m, c| m.max(c.rho_floor)),
            rho_eps_floor: 0.0,
            width,
        };
        let (s, ..) = steer_any(p, &w, inputs, &mut DriveMemo::new(), t, t, &self.x);
        let states = channel_states::<P, D>(&self.x);
        let (d1, d2) = (
            p.controller.channels[0].vppb.delta1,
            p.controller.channels[0].vppb.delta2,
        );
        let eps_need = s.channels.iter().zip(&states).fold(0.0f64, |m, (c, x)| {
            let e = c.eps_p - x.aux.q1;
            m.max(if e > 0.0 { e / d2 } else { -e / d1 })
        });
        w.rho_eps_floor = (1.0 + eps_margin) * eps_need;
        let reconnected = self.events.seen.len() == D
            && cert
                .iter()
                .zip(&self.events.seen)
                .any(|(c, seen)| c.reconnects > *seen);
        self.events.seen = cert.iter().map(|c| c.reconnects).collect();
        if reconnected {
            let ch = &p.controller.channels[0];
            let (rho, rho_eps) = CertifiedLaw::bounds(ch, &w, t, t);
            let (f, f_eps) = (
                ch.perf.restarted_at(t, restart_factor * rho.rho),
                ch.perf_eps.restarted_at(t, eps_restart_factor * rho_eps.rho),
            );
            self.reinit.rho_shift = Some(f.clock_shift);
            self.reinit.rho_eps_shift = Some(f_eps.clock_shift);
            self.events.restarts += 1;
            p.restart_clocks(&self.reinit);
        }
        for (i, c) in inputs.iter_mut().zip(cert) {
            if predict && c.in_degree == 0.0 {
                // Cut off: ξ is 0 already (no weight), and the non-local terms carry other
                // agents' errors, which would steer the estimate with no news of the leader.
                i.net.linv_xi = 0.0;
                i.net.lt_w = 0.0;
            }
        }
        w
    }

    /// The remedy, before the step [t, t + h] (docs/model.md#rho-re-initialisation): a bound
    /// that the error reaches within the step (ρ is non-increasing, so ρ(t + h) is its
    /// smallest value there; ξp is held over the step) restarts at t from REINIT_FACTOR
    /// times the error, for every dimension of the agent (they share ρ and ρε).
    fn reinit_bounds(
        &mut self,
        p: &mut Params<P, D>,
        inputs: &[ChannelInputs; D],
        ctx: &mut Ctx,
        t: f64,
        h: f64,
    ) {
        let t_end = t + h;
        let ch = &p.controller.channels[0];
        let (rho_end, rho_eps_end) = (ch.perf.eval(t_end, t_end).rho, ch.perf_eps.eval(t_end, t_end).rho);
        let xi_max = inputs.iter().fold(0.0f64, |m, i| m.max(i.net.xi_p.abs()));
        let (s, ..) = steer_any(p, &Widening::NONE, inputs, &mut DriveMemo::new(), t, t, &self.x);
        let states = channel_states::<P, D>(&self.x);
        // The smallest ρε that keeps −δ1 ρε < εp − q1 < δ2 ρε in every dimension.
        let (d1, d2) = (ch.vppb.delta1, ch.vppb.delta2);
        let eps_need = s.channels.iter().zip(&states).fold(0.0f64, |m, (c, x)| {
            let e = c.eps_p - x.aux.q1;
            m.max(if e > 0.0 { e / d2 } else { -e / d1 })
        });
        let mut restarted = false;
        if xi_max >= rho_end {
            let f = ch.perf.restarted_at(t, REINIT_FACTOR * xi_max);
            if f != ch.perf {
                self.reinit.rho_shift = Some(f.clock_shift);
                self.reinit.rho_count += 1;
                restarted = true;
            }
        }
        if eps_need >= rho_eps_end {
            let f = ch.perf_eps.restarted_at(t, REINIT_FACTOR * eps_need);
            if f != ch.perf_eps {
                self.reinit.rho_eps_shift = Some(f.clock_shift);
                self.reinit.rho_eps_count += 1;
                restarted = true;
            }
        }
        if restarted {
            if self.reinit.rho_count + self.reinit.rho_eps_count == 1 {
                ctx.warning(format!(
                    "t = {t}: an error reached its bound; rho_reinit restarts the bound at {REINIT_FACTOR} times the error (reported once, counted in rho_reinits and rho_eps_reinits)"
                ));
            }
            p.restart_clocks(&self.reinit);
        }
    }
}

impl<P: Plant<D>, const D: usize, const N: usize> Model for AgentModel<P, D, N>
where
    [f64; N]: Serialize + DeserializeOwned,
{
    const MODEL_IDENTIFIER: &'static str = P::MODEL_IDENTIFIER;
    type Static = AgentVars<P, D>;

    fn instantiate(
        _resources: Option<&Path>,
    ) -> Result<(Self, Arc<Self::Static>, Arc<ModelDescription>), String> {
        const { assert!(N == state_len::<P, D>(), "N must be state_len::<P, D>()") };
        let (desc, vars) = describe::<P, D>();
        let model = Self {
            x: [0.0; N],
            mode: ReferenceMode::Observer,
            clamps: 0,
            t0: 0.0,
            reinit: Reinit::default(),
            events: Events::default(),
            params: None,
            plant: PhantomData,
        };
        Ok((model, Arc::new(vars), Arc::new(desc)))
    }

    fn initialize(
        &mut self,
        vars: &Self::Static,
        v: &mut Values,
        ctx: &mut Ctx,
        t0: f64,
    ) -> Result<(), String> {
        // Any finite start is accepted (the FMI layer refuses the others): one before t_s,
        // where ρ would be infinite or needlessly stiff, shifts the performance functions'
        // clock instead (docs/decisions.md#start-before-t_s).
        self.params = None;
        self.mode = vars.controller.mode(v)?;
        vars.controller.validate(v)?;
        self.clamps = 0;
        self.reinit = Reinit::default();
        self.events = Events::default();
        self.t0 = t0;
        let plant = P::initial_state(&vars.plant, &v.real);
        let zeta_p0 = vars.controller.zeta_p0(&v.real, P::position(&plant));
        let mut x = [0.0; N];
        x[..P::State::LEN].copy_from_slice(plant.as_slice());
        for (l, zeta_p) in zeta_p0.into_iter().enumerate() {
            let mut c = ChannelState::default();
            c.obs.zeta_p = zeta_p;
            let o = channel_offset::<P, D>(l);
            x[o..o + ChannelState::LEN].copy_from_slice(&c.to_array());
        }
        self.x = x;
        let p = self.take_params(vars, v);
        self.write_outputs(vars, &p, &Widening::NONE, v, ctx, t0, None);
        self.keep_params(p);
        Ok(())
    }

    fn do_step(
        &mut self,
        vars: &Self::Static,
        v: &mut Values,
        ctx: &mut Ctx,
        t: f64,
        h: f64,
    ) -> Result<(), String> {
        let mut p = self.take_params(vars, v);
        let stepped = self.step_with(&mut p, vars, v, ctx, t, h);
        self.keep_params(p);
        stepped
    }

    /// A damaged serialised state is refused, not stepped.
    fn check_state(&self, _vars: &Self::Static) -> Result<(), String> {
        if !fmi2_slave::all_finite(&self.x) {
            let i = self.x.iter().position(|v| !v.is_finite()).unwrap_or_default();
            return Err(format!("state component {i} is not finite"));
        }
        // A NaN start would make every ρ NaN through the clock shift.
        if !self.t0.is_finite() {
            return Err(format!("start time {} is not finite", self.t0));
        }
        // So would a NaN clock of a restarted bound.
        for (name, shift) in [
            ("rho", self.reinit.rho_shift),
            ("rho_eps", self.reinit.rho_eps_shift),
        ] {
            if let Some(x) = shift.filter(|x| !x.is_finite()) {
                return Err(format!("the clock of the restarted {name} ({x}) is not finite"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::Unit;
    use crate::variables;
    use fmi2_slave::LogLevel;
    use formation_control::perf::PerformanceFunction;
    use formation_control::trajectory::FormationOffset;

    const M: Unit = Some("m");

    variables! {
        struct PointVars() {
            x0: parameter("x0", 2.0, M, .., "Initial position"),
            u_copy: output("u_copy", None, "The realised u, as the plant saw it"),
            u_applied: local("u_applied", None, "The u the plant received"),
        }
    }

    /// The test plant's actuator bias.
    const POINT_BIAS: f64 = 0.25;

    /// ẍ = u with u = v: the smallest plant the controller can steer.
    #[derive(Clone, Copy, Debug)]
    struct Point;

    impl Plant<1> for Point {
        const MODEL_IDENTIFIER: &'static str = "point";
        const DESCRIPTION: &'static str = "A double integrator";
        const DIMS: [&'static str; 1] = ["x"];
        const DOC_HTML: &'static str = "";
        type State = [f64; 2];
        type Vars = PointVars;
        type Controls = f64;
        type Pose = ();

        fn defaults() -> AgentDefaults<1> {
            AgentDefaults {
                k_s: [5.0],
                offset: FormationOffset::paper_uav(1),
            }
        }

        fn declare(decl: &mut Decl<'_>) -> PointVars {
            PointVars::declare(decl)
        }

        fn read(_vars: &PointVars, _r: &[f64]) -> Self {
            Point
        }

        fn initial_state(vars: &PointVars, r: &[f64]) -> [f64; 2] {
            [r[vars.x0], 0.0]
        }

        fn position(x: &[f64; 2]) -> [f64; 1] {
            [x[0]]
        }

        fn pose(_x: &[f64; 2]) {}

        fn velocity(&self, x: &[f64; 2], _pose: &()) -> [f64; 1] {
            [x[1]]
        }

        fn actuate(&self, _x: &[f64; 2], _pose: &(), v: [f64; 1]) -> ([f64; 1], f64) {
            (v, v[0])
        }

        fn faulted(&self, u: &f64, kappa: f64) -> f64 {
            kappa * u + POINT_BIAS
        }

        fn derivative(&self, x: &[f64; 2], _pose: &(), u: &f64) -> [f64; 2] {
            [x[1], *u]
        }

        fn write_outputs(vars: &PointVars, _x: &[f64; 2], u: &f64, applied: &f64, r: &mut [f64]) {
            r[vars.u_copy] = *u;
            r[vars.u_applied] = *applied;
        }
    }

    type PointModel = AgentModel<Point, 1, { state_len::<Point, 1>() }>;

    struct Instance {
        model: PointModel,
        vars: Arc<AgentVars<Point, 1>>,
        desc: Arc<ModelDescription>,
        v: Values,
    }

    impl Instance {
        fn new() -> Self {
            let (model, vars, desc) = PointModel::instantiate(None).unwrap();
            let v = desc.vars.start_values();
            Self { model, vars, desc, v }
        }

        fn initialize(&mut self, t0: f64) -> Result<(), String> {
            self.model
                .initialize(&self.vars, &mut self.v, &mut Ctx::default(), t0)
        }

        /// One step; whether it warned.
        fn step(&mut self, t: f64, h: f64) -> Result<bool, String> {
            let mut ctx = Ctx::default();
            self.model.do_step(&self.vars, &mut self.v, &mut ctx, t, h)?;
            let warned = ctx.drain().any(|(level, ..)| level == LogLevel::Warning);
            Ok(warned)
        }

        fn real(&mut self, name: &str) -> &mut f64 {
            &mut self.v.real[self.desc.vars.find(name).unwrap()]
        }

        /// A parameter changed between two steps, which no importer can do (the agents
        /// declare no tunable parameter): the model's copy of its parameters goes too.
        fn change_parameter_while_stepping(&mut self, name: &str, x: f64) {
            *self.real(name) = x;
            self.model.params = None;
        }

        fn int(&mut self, name: &str) -> &mut i32 {
            &mut self.v.int[self.desc.vars.find(name).unwrap()]
        }

        fn boolean(&mut self, name: &str) -> &mut bool {
            &mut self.v.boolean[self.desc.vars.find(name).unwrap()]
        }

        /// `n` steps of `h` from `t`; the time after them.
        fn run(&mut self, t: f64, h: f64, n: u32) -> f64 {
            for k in 0..n {
                self.step(t + h * f64::from(k), h).unwrap();
            }
            t + h * f64::from(n)
        }
    }

    #[test]
    fn an_actuator_fault_applies_kappa_u_plus_b_inside_its_window_only() {
        let mut i = Instance::new();
        *i.real("act_fault_start") = 0.1;
        *i.real("act_fault_end") = 0.2;
        *i.real("act_kappa") = 0.4;
        i.initialize(1e-3).unwrap();
        let h = 1e-3;
        let mut inside = 0;
        for k in 0..300u32 {
            let t = 1e-3 + h * f64::from(k);
            i.step(t, h).unwrap();
            // The outputs are those of the communication point t + h.
            let t_out = t + h;
            let (u, applied) = (*i.real("u_copy"), *i.real("u_applied"));
            assert_eq!(u, *i.real("u_x"), "the commanded u is the controller's");
            if (0.1..0.2).contains(&t_out) {
                inside += 1;
                assert_eq!(applied, 0.4 * u + POINT_BIAS, "t = {t_out}: inside [0.1, 0.2)");
            } else {
                assert_eq!(applied, u, "t = {t_out}: outside the window");
            }
        }
        assert_eq!(inside, 100, "one communication point per ms of the window");
    }

    #[test]
    fn an_actuator_fault_changes_the_trajectory_and_the_default_does_not() {
        let run = |kappa: f64| {
            let mut i = Instance::new();
            *i.real("act_fault_start") = 0.05;
            *i.real("act_fault_end") = 0.5;
            *i.real("act_kappa") = kappa;
            i.initialize(1e-3).unwrap();
            i.run(1e-3, 1e-3, 400);
            *i.real("pos_x")
        };
        // κ = 1 with the test plant's bias still moves the point; without a window nothing
        // changes, whatever κ.
        let mut nominal = Instance::new();
        *nominal.real("act_kappa") = 0.0;
        nominal.initialize(1e-3).unwrap();
        nominal.run(1e-3, 1e-3, 400);
        let mut default = Instance::new();
        default.initialize(1e-3).unwrap();
        default.run(1e-3, 1e-3, 400);
        assert_eq!(
            *nominal.real("pos_x"),
            *default.real("pos_x"),
            "an empty window is no fault"
        );
        assert_ne!(run(0.3), *default.real("pos_x"));
        assert_ne!(run(0.3), run(0.6));
    }

    #[test]
    fn out_of_range_law_and_fault_parameters_are_refused_naming_the_range_and_the_fix() {
        /// What is wrong, how to make it so, what the error must say.
        type Case = (&'static str, fn(&mut Instance), &'static [&'static str]);
        let cases: [Case; 4] = [
            (
                "law",
                |i| *i.int("law") = 3,
                &[
                    "law = 3",
                    "[0, 2]",
                    "0 for the paper",
                    "1 for the constant-gain",
                    "2 for the certified",
                ],
            ),
            (
                "kappa",
                |i| *i.real("act_kappa") = 1.5,
                &["act_kappa = 1.5", "[0, 1]"],
            ),
            (
                "start",
                |i| *i.real("act_fault_start") = f64::NAN,
                &["act_fault_start", "not finite"],
            ),
            ("rho_c", |i| *i.real("rho_c") = 0.0, &["rho_c = 0", "positive"]),
        ];
        for (what, set, needles) in cases {
            let mut i = Instance::new();
            set(&mut i);
            let err = i.initialize(1e-3).unwrap_err();
            for n in needles {
                assert!(err.contains(n), "{what}: {err:?} lacks {n:?}");
            }
        }
    }

    /// An instance that has run 6 s (ρ at ρ∞) with a small ξp, then sees ξp = `xi`.
    fn converged_then_xi(reinit: bool, xi: f64) -> (Instance, f64) {
        let mut i = Instance::new();
        *i.boolean("rho_reinit") = reinit;
        *i.real("h_radius") = 0.0;
        *i.real("xi_p_x") = 0.01;
        i.initialize(1e-3).unwrap();
        let t = i.run(1e-3, 1e-2, 600);
        *i.real("xi_p_x") = xi;
        (i, t)
    }

    #[test]
    fn with_a_tunable_parameter_a_change_between_steps_is_seen_by_the_next_step() {
        // As `rho_reinit_restarts_rho_eps_when_the_formation_error_leaves_its_boundary`, but
        // the table is taken to declare a tunable parameter and the copy is not dropped.
        let (mut i, t) = converged_then_xi(true, 0.01);
        Arc::get_mut(&mut i.vars).expect("the test's own").tunable = true;
        *i.real("h_offset_x") = 2.0;
        i.step(t, 1e-3).unwrap();
        assert_eq!(*i.real("rho_eps_reinits"), 1.0, "the jump of the offset was seen");
    }

    #[test]
    fn the_parameters_kept_from_initialization_step_like_parameters_read_at_every_step() {
        // Through a restart of ρ (its clock shift is applied to the kept copy at every step).
        let run = |read_every_step: bool| {
            let mut i = Instance::new();
            *i.boolean("rho_reinit") = true;
            *i.real("h_radius") = 0.0;
            *i.real("xi_p_x") = 0.01;
            i.initialize(1e-3).unwrap();
            let mut t = 1e-3;
            // ρ converges (as in converged_then_xi), then a jump of ξp restarts it.
            for k in 0..650 {
                let h = if k < 600 { 1e-2 } else { 1e-3 };
                if k == 600 {
                    *i.real("xi_p_x") = 0.7;
                }
                if read_every_step {
                    i.model.params = None;
                }
                i.step(t, h).unwrap();
                t += h;
            }
            let bits: Vec<u64> = i.v.real.iter().map(|x| x.to_bits()).collect();
            (bits, *i.real("rho_reinits"))
        };
        let (kept, restarts) = run(false);
        assert!(restarts >= 1.0, "the run restarted ρ");
        assert_eq!(kept, run(true).0, "every value bit for bit");
    }

    #[test]
    fn rho_reinit_restarts_rho_above_xi_and_it_decays_to_rho_inf() {
        let f = PerformanceFunction::observer_paper();
        let (mut i, t) = converged_then_xi(true, 0.7);
        assert_eq!(*i.real("rho"), 0.1, "converged before the jump");
        let h = 1e-3;
        i.step(t, h).unwrap();
        assert_eq!(*i.real("rho_reinits"), 1.0);
        assert_eq!(*i.real("observer_clamps"), 0.0, "restarted instead of clamped");
        // Restarted at t from 2 |ξp| = 1.4 on the paper's curve: ρ(t + h) of that curve.
        let restarted = f.restarted_at(t, REINIT_FACTOR * 0.7);
        let rho = *i.real("rho");
        assert_eq!(rho, restarted.eval(t + h, t + h).rho);
        assert!(rho > 0.7 && rho < 1.4, "{rho}");
        // The error goes away; ρ decays to ρ∞ without another restart.
        *i.real("xi_p_x") = 0.0;
        let mut prev = rho;
        let mut now = t + h;
        for _ in 0..600 {
            i.step(now, 1e-2).unwrap();
            now += 1e-2;
            let rho = *i.real("rho");
            assert!(rho <= prev, "ρ does not increase: {rho} after {prev}");
            prev = rho;
        }
        assert_eq!(*i.real("rho"), 0.1, "back at rho_inf 6 s after the restart");
        assert_eq!(*i.real("rho_reinits"), 1.0);
    }

    #[test]
    fn without_rho_reinit_the_same_jump_is_clamped_and_nothing_restarts() {
        let (mut i, t) = converged_then_xi(false, 0.7);
        i.step(t, 1e-3).unwrap();
        assert_eq!(*i.real("rho"), 0.1);
        assert_eq!(*i.real("observer_clamps"), 1.0);
        assert_eq!(*i.real("rho_reinits"), 0.0);
    }

    #[test]
    fn rho_reinit_restarts_rho_eps_when_the_formation_error_leaves_its_boundary() {
        let (mut i, t) = converged_then_xi(true, 0.01);
        assert_eq!(*i.real("rho_eps"), 0.3);
        // A jump of the formation offset by 2 m puts εp far outside ±ρε.
        i.change_parameter_while_stepping("h_offset_x", 2.0);
        let h = 1e-3;
        i.step(t, h).unwrap();
        assert_eq!(*i.real("rho_eps_reinits"), 1.0);
        assert_eq!(*i.real("rho_reinits"), 0.0, "the observer error stayed inside ρ");
        let (lo, hi, e) = (*i.real("vppb_lo_x"), *i.real("vppb_hi_x"), *i.real("form_err_x"));
        assert!(lo < e && e < hi, "back inside the boundary: {lo} < {e} < {hi}");
        assert!(*i.real("rho_eps") > 2.0, "ρε restarted near 2 × 2 m");
    }

    #[test]
    fn the_constant_gain_law_keeps_reporting_the_papers_envelope() {
        let mut i = Instance::new();
        *i.int("law") = 1;
        i.initialize(1e-3).unwrap();
        let t = i.run(1e-3, 1e-3, 100);
        let f = PerformanceFunction::observer_paper();
        assert_eq!(*i.real("rho"), f.eval(t, t).rho);
        let rho_eps = PerformanceFunction::formation_paper().eval(t, t).rho;
        assert_eq!(*i.real("rho_eps"), rho_eps);
        let q1 = *i.real("q1_x");
        assert_eq!(*i.real("vppb_hi_x"), rho_eps + q1);
        // A ξp far outside ρ is no problem for the law: counted against the envelope, finite.
        *i.real("xi_p_x") = 1e3;
        i.step(t, 1e-3).unwrap();
        assert_eq!(*i.real("observer_clamps"), 1.0);
        assert_all_finite(&i, "law = 1 with |xi_p| >> rho");
    }

    #[test]
    fn the_plant_variables_follow_the_controller_variables() {
        let (desc, _) = describe::<Point, 1>();
        let names: Vec<&str> = desc.vars.vars().iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names.first(), Some(&"k1"));
        // The certified law's variables come last, so that the others keep their references.
        assert_eq!(
            &names[names.len() - 18..],
            [
                "rho",
                "rho_eps",
                "observer_clamps",
                "rho_reinits",
                "rho_eps_reinits",
                "x0",
                "u_copy",
                "u_applied",
                "cert_width",
                "cert_eps_margin",
                "cert_restart_factor",
                "cert_eps_restart_factor",
                "cert_predict",
                "rho_floor_x",
                "in_degree_x",
                "reconnects_x",
                "event_restarts",
                "cert_release_accel",
            ]
        );
    }

    #[test]
    fn the_observer_starts_at_the_agent_plus_its_offset() {
        let mut i = Instance::new();
        *i.real("zeta_p0_offset_x") = 0.5;
        i.initialize(1e-3).unwrap();
        assert_eq!(*i.real("pos_x"), 2.0);
        assert_eq!(*i.real("zeta_p_x"), 2.5);
    }

    #[test]
    fn the_plant_outputs_see_the_realised_u() {
        let mut i = Instance::new();
        i.initialize(1e-3).unwrap();
        i.step(1e-3, 1e-2).unwrap();
        let u = *i.real("u_x");
        assert_ne!(u, 0.0);
        assert_eq!(*i.real("u_copy"), u);
    }

    /// Every Real the instance shows is finite.
    fn assert_all_finite(i: &Instance, when: &str) {
        for (vr, x) in i.v.real.iter().enumerate() {
            let name = &i.desc.vars.vars()[vr].name;
            assert!(x.is_finite(), "{when}: {name} = {x}");
        }
    }

    #[test]
    fn a_run_can_start_at_zero_and_its_outputs_are_finite() {
        let mut i = Instance::new();
        *i.real("xi_p_x") = 0.05;
        i.initialize(0.0).unwrap();
        assert_all_finite(&i, "t = 0");
        for k in 0..100 {
            i.step(1e-3 * f64::from(k), 1e-3).unwrap();
            assert_all_finite(&i, &format!("step {k}"));
        }
    }

    #[test]
    fn a_run_can_start_before_zero() {
        let mut i = Instance::new();
        i.initialize(-2.0).unwrap();
        assert_all_finite(&i, "t = -2");
        i.step(-2.0, 1e-3).unwrap();
        assert_all_finite(&i, "t = -1.999");
    }

    #[test]
    fn before_t_s_the_performance_functions_run_on_a_clock_that_reads_t_s_at_the_start() {
        let (rho, rho_eps) = (
            PerformanceFunction::observer_paper(),
            PerformanceFunction::formation_paper(),
        );
        for (t0, t_s) in [(0.0, 1e-3), (0.0, 0.01), (-1.0, 1e-3), (4e-4, 1e-3)] {
            let mut i = Instance::new();
            *i.real("t_s") = t_s;
            i.initialize(t0).unwrap();
            // At the start ρ(t_s), not ρ(t0): |ξ_p| < ρ holds for any sensible initial error.
            // (t0 + (t_s − t0) is t_s up to a rounding unless t0 = 0.)
            for (name, f) in [("rho", rho), ("rho_eps", rho_eps)] {
                let want = f.eval(t_s, t_s).rho;
                let got = *i.real(name);
                assert!(
                    (got - want).abs() <= 1e-12 * want,
                    "t0 = {t0}: {name} {got} vs {want}"
                );
                if t0 == 0.0 {
                    assert_eq!(got, want, "t0 = 0: {name}");
                }
            }
            let mut t = t0;
            for _ in 0..10 {
                i.step(t, 1e-3).unwrap();
                t += 1e-3;
            }
            let tau = t + (t_s - t0);
            assert_eq!(*i.real("rho"), rho.eval(tau, tau).rho, "t0 = {t0}, t = {t}");
        }
    }

    #[test]
    fn a_start_at_or_after_t_s_is_not_shifted() {
        let f = PerformanceFunction::observer_paper();
        for t0 in [1e-3, 0.5] {
            let mut i = Instance::new();
            i.initialize(t0).unwrap();
            assert_eq!(*i.real("rho"), f.eval(t0, t0).rho, "t0 = {t0}");
        }
    }

    /// (ζp, pos, q1) after `n` steps of 1 ms from `t0`, with a time-invariant formation
    /// offset and constant inputs, so that only the performance functions see the time.
    fn time_invariant_run(t0: f64, n: u32) -> [f64; 3] {
        let mut i = Instance::new();
        *i.real("h_radius") = 0.0;
        *i.real("xi_p_x") = 0.05;
        *i.real("linv_xi_x") = 0.02;
        i.initialize(t0).unwrap();
        for k in 0..n {
            i.step(t0 + 1e-3 * f64::from(k), 1e-3).unwrap();
        }
        [*i.real("zeta_p_x"), *i.real("pos_x"), *i.real("q1_x")]
    }

    #[test]
    fn a_start_at_zero_runs_like_the_paper_start_at_t_s_when_only_the_bounds_see_the_time() {
        // The shift makes a run from 0 the run from t_s, 1 ms earlier; only the rounding of
        // the stage times (k h + t_s instead of t_s + k h, plus half steps) differs.
        for n in [1, 50, 500] {
            let (a, b) = (time_invariant_run(0.0, n), time_invariant_run(1e-3, n));
            for (x, y) in a.iter().zip(&b) {
                assert!(
                    (x - y).abs() <= 1e-9 * y.abs().max(1e-3),
                    "after {n} steps: {a:?} vs {b:?}"
                );
            }
        }
    }

    #[test]
    fn a_step_that_needs_too_many_internal_steps_is_refused() {
        let mut i = Instance::new();
        i.initialize(1e-3).unwrap();
        let err = i
            .step(1e-3, 1e-3 * (MAX_INTERNAL_STEPS as f64 + 10.0))
            .unwrap_err();
        assert!(err.contains("internal steps"), "{err}");
    }

    #[test]
    fn lost_prescribed_performance_is_warned_once_and_counted_every_step() {
        let mut i = Instance::new();
        i.initialize(1e-3).unwrap();
        // ξp far outside ±ρ: the observer has to clamp.
        *i.real("xi_p_x") = 1e3;
        let warned: Vec<bool> = (0..3)
            .map(|k| i.step(1e-3 * f64::from(k + 1), 1e-3).unwrap())
            .collect();
        assert_eq!(warned, [true, false, false]);
        assert_eq!(*i.real("observer_clamps"), 3.0);
    }

    #[test]
    fn a_state_with_a_non_finite_component_is_refused() {
        let mut i = Instance::new();
        i.model.x[3] = f64::NAN;
        assert_eq!(
            i.model.check_state(&i.vars).unwrap_err(),
            "state component 3 is not finite"
        );
    }
}
