//! Quasi-static equilibrium of the compliantly held peg.
//!
//! Unknown: the actual peg pose `x`. Given the commanded pose `x_c`, the holder's spring wrench
//! `K (x_c - x)` (acting at the compliance centre), the contact wrench `W_c(x)` and the peg's weight
//! balance: `K (x_c - x) + W_c(x) + W_g = 0`, written about the peg tip.
//!
//! Each sub-step is solved by damped Newton, started from the previous equilibrium moved on as
//! the last sub-step moved it when the command repeats or nearly does (a secant predictor,
//! `predicted_start`; where the same sub-step from the same pose was solved before, as in a
//! controller's limit cycle, where that one ended: `Answers`; otherwise from the previous
//! equilibrium itself), with the consistent
//! tangent: the holder's stiffness (with the geometric term of its turning lever) plus each
//! contact's `G^T K_i G`, `K_i` the exact derivative of the penalty-and-friction law (the spring
//! for a sticking sample; for a sliding one the normal spring, the friction cap's growth with it
//! and the turning of the slip direction). Sliding makes it non-symmetric: LU.
//! A backtracking line search on the residual norm keeps the stiff penalty contacts from
//! overshooting; it is nonmonotone (a trial must beat a weighted mean of the recent merits, not
//! the current one: see `Reference`), so a full step across a stick/slip change that raises the
//! residual for one iteration is not cut; after a cut step the contacts just beyond the accepted
//! point join the next tangent (`LOOKAHEAD_BELOW`), and no Newton step is longer than half a
//! sub-step (`MAX_STEP_FRACTION`), so the iterates stay with the equilibrium the path leads to.
//! It converges in two to four iterations on a benign step
//! (the peg sliding down one wall); on the motions of recorded campaigns ([`crate::replay`]) the
//! mean is 5.4 (10 from the secant predictor alone): near
//! stick/slip and active-set changes (two-point contact, a rim riding over an edge, a face or the
//! edge ring reached within one step) full steps are cut to a few percent by the line search,
//! which gives a direction up after 20 halvings (see `MAX_BACKTRACKS`). The tangent is the exact
//! derivative (it agrees with central finite differences to about 1e-4 except where a sample sits
//! on a kink), so the slow cases are the law's kinks, not a wrong Jacobian.
//!
//! When it does not, the sub-step is solved again in two phases: first with every friction cap
//! held at the previous sub-step's value, where each force is an energy gradient, the tangent is
//! symmetric positive definite and an Armijo line search on the energy cannot fail (a contact that
//! a rejected full step ran into is added to the next tangent, so Newton stops crawling towards
//! it); then the exact law from there. A sub-step that still fails is halved, up to six times
//! (continuation); at the deepest halving a fixed point on the friction caps takes over
//! (`solve_with_caps_fixed_point`), and only if that fails too is the best iterate kept and
//! counted in [`SolverStats::unconverged`](crate::SolverStats). Deterministic throughout: no
//! randomness, fixed iteration order, so the same inputs give bit-identical results.

use crate::contact::{Active, BodyPose, ContactModel, Memory, add_point_stiffness, skew};
use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

/// Lever length that weighs moments against forces in the residual norm, m.
const MOMENT_SCALE_M: f64 = 0.01;

/// Step halvings a line search tries before it gives the direction up: the shortest trial is
/// 2^-19 of the Newton step, a few nanometres for the sub-millimetre steps here. Shorter trials
/// (the solver used to go on to 2^-29) almost never pass, and when they do they move the peg by
/// less than a tenth of a nanometre: that is a stalled solve, and giving up sends it on to its
/// fallback (from the energy phase to the exact law; from the exact law to the two-phase solve,
/// then to halving the sub-step) ten evaluations sooner. Measured on the replay workload
/// (`blindfold sim bench`): 20 is fastest with the fewest unconverged sub-steps of 12-30
/// (12: 112 unconverged sub-steps, residuals up to 5 N; 20: 30, 0.87 N; 30: 57, 1.63 N).
const MAX_BACKTRACKS: usize = 20;

/// How short the accepted step must be, as a fraction of the Newton step, for the next
/// iteration's tangent to get a lookahead: the stiffness of the contacts active at the shallowest
/// line-search trial that was rejected (the trial at twice the accepted fraction).
///
/// Why that trial, not the full step: where a Newton step runs into a surface the tangent does not
/// know (at a two- or three-point contact it knows nothing of the peg's side about to lie against
/// the bore, or its rim against a face), the full step's trial touches 40 to 135 samples at the
/// depth of the whole step, with levers, normals and slip directions those samples do not have
/// where the peg meets the surface. With their stiffness as the lookahead the next step was a few
/// nanometres long and ended short of the contacts it assumed; then the long step again. On the
/// replay the sub-steps whose first attempt failed that way (3 % of them) took 48 % of the contact
/// evaluations. The shallowest rejected trial holds the contacts just beyond the accepted point, at
/// little depth: what the peg meets next. Measured on the replay (`blindfold sim bench`, contact
/// evaluations per motion on the first set / today's default controller's set / the first with
/// 0.03 mm positioning noise): the full step's lookahead below 1/16 (the previous rule) 38.6 /
/// 26.8 / 69.7; the shallowest rejected trial's below 1/16 33.5 / 21.4 / 63.3, below 1/4 (this
/// value) 27.9 / 18.7 / 56.2, after any cut 27.5 / 21.0 / 54.6; the full step's below 1/4 54.3 on
/// the first set. Only with [`MAX_STEP_FRACTION`]: alone, the longer steps it allows carried
/// turned square pegs on the chamfer edge into equilibria that the same campaigns with 10x shorter
/// sub-steps do not reach (docs/EXPERIMENTS.md, simulator speed, seventh round).
const LOOKAHEAD_BELOW: f64 = 0.5;

/// The longest Newton step, as a fraction of the longest sub-step (`[solver] max_substep_m` and
/// `max_substep_rad`, each part on its own; a longer step is scaled down whole, its direction
/// kept).
///
/// Why: a sub-step follows the quasi-static path from the previous equilibrium, and where a
/// sub-step admits more than one frictional equilibrium (a peg that may stick on an edge or slip
/// off it) Newton finds the one whose basin its iterates stay in. A step longer than the sub-step
/// itself can leave that basin: with [`LOOKAHEAD_BELOW`]'s longer steps two turned square pegs
/// read fz 7.3 and 9.3 N where the same campaigns with 10x shorter sub-steps read 19.9 and 18.7 N,
/// and even before it, in campaigns with the robot's 0.03 mm positioning noise, two readings came
/// out 4.9 and 6.3 N from the finer run's. At half the sub-step the turned pegs' jumps and the
/// 6.3 N one do not happen (the 4.9 N one stays with this lookahead; with the previous one the
/// bound removes it too), at 1x the jumps stay, at 0.25x and 0.35x they are gone with more small
/// branches; the cost is unchanged, 27.7 against 27.9 evaluations per motion on the replay. The
/// peg still moves as far as the equilibrium is, in more iterations when that is far (a slip off
/// an edge).
const MAX_STEP_FRACTION: f64 = 0.5;

/// How one sub-step is solved: the iteration budget, the convergence tolerance and the longest
/// Newton step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Settings {
    /// Newton iterations a solve may take.
    pub max_iterations: usize,
    /// Force residual at which a solve has converged, N (moments: this times `MOMENT_SCALE_M`).
    pub tolerance_n: f64,
    /// The longest Newton step's translation, m ([`MAX_STEP_FRACTION`]).
    pub max_step_m: f64,
    /// The longest Newton step's rotation, rad.
    pub max_step_rad: f64,
}

impl Settings {
    /// From the solver's configuration.
    pub fn new(solver: &crate::config::SolverConfig) -> Self {
        Settings {
            max_iterations: solver.max_iterations,
            tolerance_n: solver.tolerance_n,
            max_step_m: MAX_STEP_FRACTION * solver.max_substep_m,
            max_step_rad: MAX_STEP_FRACTION * solver.max_substep_rad,
        }
    }

    /// `step` scaled down whole so that neither part is longer than allowed.
    fn bounded(&self, step: Vector6<f64>) -> Vector6<f64> {
        let over =
            (step.fixed_rows::<3>(0).norm() / self.max_step_m).max(step.fixed_rows::<3>(3).norm() / self.max_step_rad);
        if over > 1.0 { step / over } else { step }
    }
}

/// The weight of the past in the exact-law line search's nonmonotone reference ([`Reference`]):
/// 0 is the plain monotone search. Measured on the replay workload by contact evaluations per
/// motion (`blindfold sim bench --density 0.5,2,4`, at x1 / x0.5 / x2 / x4 the sampling density):
/// 0 (monotone) 84 / 107 / 115 / 174; 0.1: 69 / 60 / 94 / 132; 0.2: 57 / 54 / 77 / 104; 0.3: 57 /
/// 47 / 72 / 96; 0.4: 55 / 44 / 70 / 90 with more sub-steps halved; 0.5: 59 / 46 / 74 / 95 with
/// 144 halved at x1 (75 at 0.2). Against the replay with sub-steps ten times shorter (a nearly
/// continuous path) the readings' mean error grows with the weight, 0.0155 N monotone, 0.0158 N at
/// 0.2, 0.0160 N at 0.3 (median and p99 unchanged): a larger weight accepts steps that land in
/// another of the frictional equilibria a little more often. 0.2 takes the whole speed-up at the
/// default density for the least of that.
const NONMONOTONE_ETA: f64 = 0.2;

/// The acceptance reference of a nonmonotone line search (Zhang & Hager, SIAM J. Optim. 14(4),
/// 2004): a weighted mean of the merits of the iterates so far, `C_k = (eta Q_{k-1} C_{k-1} +
/// f_k) / Q_k` with `Q_k = eta Q_{k-1} + 1`, never below the current merit. A trial step is
/// accepted when it decreases the merit sufficiently against `C_k` instead of against the
/// current merit alone.
///
/// Why: the residual of the exact friction law is only piecewise smooth; where contacts change
/// between sticking and sliding the full Newton step (the one that converges fast) often raises
/// the residual norm for one iteration before it falls, and the monotone search cut such steps to
/// a few percent, crawling until the iteration budget ran out and the sub-step went to its
/// fallback or was halved. Allowing a bounded increase against the recent mean keeps most of those
/// full steps; every sub-step still ends only at the same residual tolerance, so this changes the
/// path of the iteration, not the law it solves.
#[derive(Debug, Clone, Copy)]
struct Reference {
    eta: f64,
    /// `C_k`; meaningless while `q` is 0.
    c: f64,
    /// `Q_k`; 0 before the first merit.
    q: f64,
}

impl Reference {
    fn new(eta: f64) -> Self {
        Reference { eta, c: 0.0, q: 0.0 }
    }

    /// Takes the merit of the current iterate; returns the reference its trial steps must beat.
    fn update(&mut self, merit: f64) -> f64 {
        if self.q == 0.0 {
            self.c = merit;
            self.q = 1.0;
        } else {
            let q = self.eta * self.q + 1.0;
            self.c = (self.eta * self.q * self.c + merit) / q;
            self.q = q;
        }
        self.c.max(merit)
    }
}

/// The compliant holder and the peg's weight.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Holder {
    /// Translational stiffness, N/m.
    pub k_lin: Vector3<f64>,
    /// Rotational stiffness, N m/rad.
    pub k_rot: Vector3<f64>,
    /// Compliance centre height above the tip, m.
    pub centre_m: f64,
    /// Peg weight, N (positive).
    pub weight_n: f64,
    /// Height of the peg's centre of mass above the tip, m.
    pub com_m: f64,
}

/// Residual wrench (about the tip) and tangent stiffness.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Residual {
    pub force: Vector3<f64>,
    pub moment: Vector3<f64>,
    /// Zero until [`Residual::add_tangent`].
    pub stiffness: Matrix6<f64>,
    /// Total potential energy (holder, gravity, contacts), J.
    pub energy_j: f64,
    /// The holder's spring force and its lever from the tip, for the tangent.
    f_spring: Vector3<f64>,
    lever_c: Vector3<f64>,
}

impl Residual {
    fn merit(&self) -> f64 {
        self.force.norm_squared() + (self.moment / MOMENT_SCALE_M).norm_squared()
    }

    fn converged(&self, tolerance_n: f64) -> bool {
        self.force.norm() < tolerance_n && self.moment.norm() < tolerance_n * MOMENT_SCALE_M
    }

    /// Fills in the tangent stiffness: the contacts' (`contact`, from the evaluation's active
    /// contacts) plus the holder's.
    fn add_tangent(&mut self, holder: &Holder, contact: &Matrix6<f64>) {
        let mut stiffness = *contact;
        add_point_stiffness(&mut stiffness, &Matrix3::from_diagonal(&holder.k_lin), &self.lever_c);
        // Geometric term: the spring force's lever turns with the peg, d(l x f)/dphi = [f]x [l]x.
        let geometric = -(skew(&self.f_spring) * skew(&self.lever_c));
        for i in 0..3 {
            for j in 0..3 {
                stiffness[(i + 3, j + 3)] += geometric[(i, j)];
            }
        }
        for i in 0..3 {
            stiffness[(i + 3, i + 3)] += holder.k_rot[i];
        }
        self.stiffness = stiffness;
    }
}

/// The residual at `pose` without its tangent; the active contacts go to `actives` (see
/// [`ContactModel::evaluate`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn residual(
    model: &ContactModel,
    holder: &Holder,
    pose: &BodyPose,
    cmd: &BodyPose,
    prev: &BodyPose,
    memory: &Memory,
    implicit: bool,
    actives: &mut Vec<Active>,
) -> Residual {
    let ev = model.evaluate(pose, prev, memory, implicit, actives);
    let axis = pose.rotation().column(2).into_owned();
    let lever_c = axis * holder.centre_m;
    let centre = pose.t + lever_c;
    let centre_cmd = cmd.t + cmd.rotation().column(2) * holder.centre_m;
    let f_spring = holder.k_lin.component_mul(&(centre_cmd - centre));
    // The holder's rotation, computed once for its moment and its energy (an `atan2`).
    let phi = (cmd.q * pose.q.inverse()).scaled_axis();
    let m_spring = holder.k_rot.component_mul(&phi);
    let f_gravity = Vector3::new(0.0, 0.0, -holder.weight_n);
    let lever_g = axis * holder.com_m;
    let force = ev.force + f_spring + f_gravity;
    let moment = ev.moment + lever_c.cross(&f_spring) + m_spring + lever_g.cross(&f_gravity);
    let energy_j = residual_energy(holder, pose, &phi, &centre_cmd, &centre, &lever_g, ev.energy_j);
    Residual { force, moment, stiffness: Matrix6::zeros(), energy_j, f_spring, lever_c }
}

/// The residual at `pose` with its tangent.
#[allow(clippy::too_many_arguments)]
fn residual_with_tangent(
    model: &ContactModel,
    holder: &Holder,
    pose: &BodyPose,
    cmd: &BodyPose,
    prev: &BodyPose,
    memory: &Memory,
    implicit: bool,
    actives: &mut Vec<Active>,
) -> Residual {
    let mut r = residual(model, holder, pose, cmd, prev, memory, implicit, actives);
    r.add_tangent(holder, &model.stiffness(actives, implicit));
    r
}

/// Total potential energy: the holder's springs, gravity and the contacts' `contact_j`.
#[inline]
fn residual_energy(
    holder: &Holder,
    pose: &BodyPose,
    phi: &Vector3<f64>,
    centre_cmd: &Vector3<f64>,
    centre: &Vector3<f64>,
    lever_g: &Vector3<f64>,
    contact_j: f64,
) -> f64 {
    let d_c = centre_cmd - centre;
    0.5 * d_c.dot(&holder.k_lin.component_mul(&d_c))
        + 0.5 * phi.dot(&holder.k_rot.component_mul(phi))
        + holder.weight_n * (pose.t.z + lever_g.z)
        + contact_j
}

/// Applies the twist `(dt, dphi)` (world frame, rotation about the tip) to `pose`.
pub(crate) fn apply_twist(pose: &BodyPose, twist: &Vector6<f64>, alpha: f64) -> BodyPose {
    let dt = Vector3::new(twist[0], twist[1], twist[2]) * alpha;
    let dphi = Vector3::new(twist[3], twist[4], twist[5]) * alpha;
    let mut q = UnitQuaternion::from_scaled_axis(dphi) * pose.q;
    q.renormalize();
    BodyPose { t: pose.t + dt, q }
}

/// Passes of [`solve_with_caps_fixed_point`]: on the replay workload the sub-steps that reach it
/// converge within 8 (within 9 at other sampling densities, where a few do not in 30 and are
/// counted unconverged).
const CAP_FIXED_POINT_PASSES: usize = 30;

/// The last resort for a sub-step that the exact law's Newton did not solve even at the deepest
/// halving: a fixed point on the friction caps. Each pass holds every cap at `mu` times the
/// normal force of the current iterate and minimises the energy with those caps (a symmetric
/// positive definite Newton whose Armijo line search cannot fail), then takes one exact-law step
/// from there; the exact law holds where the caps stop changing. Slow (each pass is a whole energy
/// solve) but it needs no derivative of the cap, whose kinks are what stall the exact Newton:
/// it is only reached by a few sub-steps in ten thousand. Returns the best of `best` and its
/// exact-law iterates; `caps` is scratch space.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_with_caps_fixed_point(
    model: &ContactModel,
    holder: &Holder,
    best: &Solved,
    cmd: &BodyPose,
    prev: &BodyPose,
    memory: &Memory,
    caps: &mut Memory,
    settings: &Settings,
    ws: &mut Workspace,
) -> Solved {
    let mut best = *best;
    let mut iterations = 0;
    let mut x = best.pose;
    for _ in 0..CAP_FIXED_POINT_PASSES {
        model.caps_at(&x, prev, memory, caps);
        // Half the tolerance, so that the caps' change, not the inner solve, is what is left.
        let held = solve(
            model,
            holder,
            &x,
            cmd,
            prev,
            caps,
            false,
            &Settings { tolerance_n: 0.5 * settings.tolerance_n, ..*settings },
            ws,
        );
        x = held.pose;
        let exact = solve(model, holder, &x, cmd, prev, memory, true, &Settings { max_iterations: 1, ..*settings }, ws);
        iterations += held.iterations + exact.iterations;
        if exact.converged || exact.residual_n < best.residual_n {
            best = exact;
        }
        if best.converged {
            break;
        }
    }
    Solved { iterations, ..best }
}

/// A solved sub-step, remembered for the next one's starting guess ([`predicted_start`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct LastSubstep {
    /// The equilibrium it started from.
    pub from: BodyPose,
    /// Its command: the holder target's twist (translation m, rotation about the tip rad).
    pub command: Vector6<f64>,
}

/// How far a command may turn from the last one for the secant predictor: its part across the
/// last command's direction, relative to its length (the sine of the angle between them: 30
/// degrees). The commands of one motion are exactly parallel; the same motion again under the
/// robot's positioning noise (0.03 mm on a 0.25 mm sub-step) is a few degrees off, and the
/// primitive motions' other directions are 90 or 180 degrees away. Measured on the replay with
/// that noise (`sim bench --sim-config` with `[robot] position_noise_std_m = 3e-5`): contact
/// evaluations per motion 85.8 for exactly parallel commands only, 83.7 at 0.05, 72.0 at 0.2,
/// 69.7 at 0.5, 69.7 at 0.8; 83.0 against 94.3 with the noise per pose. Without noise nothing
/// changes: no command there is within 30 degrees of the last unless it is parallel to it.
const MAX_TURN_FROM_LAST: f64 = 0.5;

/// Where Newton starts the sub-step commanded by `command` from the equilibrium `prev`: a secant
/// predictor. When the command is the last sub-step's, a fraction of it (the second half of a
/// halved sub-step, the next sub-step of a repeated motion) or close to its direction (the same
/// motion again, with the robot's positioning noise: [`MAX_TURN_FROM_LAST`]), the peg is assumed
/// to move again as it just did, scaled by the command's projection on the last one; otherwise
/// `None`, and the sub-step starts where the peg is. (A sub-step that repeats one solved before
/// starts where that one ended instead: [`Answers`].)
///
/// Why it matters: at `prev` every sliding contact sits exactly on its friction cone (its anchor
/// was dragged there when the sub-step was committed), the kink of the friction law, so the
/// first tangent is the sticking one (the tangential penalty spring, 500 times the holder's
/// stiffness) and the first steps are cut to micrometres; from the predicted pose the contacts
/// that keep sliding start inside their sliding branch. It changes only where the iteration
/// starts: every sub-step still ends at the same tolerance on the same law, and the friction
/// memory still comes from `prev`. On the replay workload it takes the mean Newton iterations per
/// sub-step from 16.3 to 11.4 and the sub-steps accepted unconverged from 30 to 3 (see
/// docs/EXPERIMENTS.md, simulator speed).
pub(crate) fn predicted_start(prev: &BodyPose, last: Option<&LastSubstep>, command: &Vector6<f64>) -> Option<BodyPose> {
    let last = last?;
    fraction_along(&last.command, command).map(|fraction| apply_twist(prev, &twist_between(&last.from, prev), fraction))
}

/// The projection of `command` on `last` (as a multiple of `last`) when `command` points the same
/// way within [`MAX_TURN_FROM_LAST`]; `None` otherwise.
fn fraction_along(last: &Vector6<f64>, command: &Vector6<f64>) -> Option<f64> {
    let last_norm2 = last.norm_squared();
    if last_norm2 == 0.0 {
        return None;
    }
    let fraction = last.dot(command) / last_norm2;
    if fraction.is_nan() || fraction <= 0.0 || (command - last * fraction).norm() > MAX_TURN_FROM_LAST * command.norm()
    {
        return None;
    }
    Some(fraction)
}

/// How many sub-steps [`Answers`] keeps: one per direction and index within a motion (a full
/// primitive step is two sub-steps at the default `max_substep_m`), so a cycle through six
/// directions; beyond that the oldest go. On the replay 4, 12 and 24 give the same runs: its
/// cycles span at most three motions.
const ANSWERS_KEPT: usize = 12;

/// How close a sub-step's start pose and command must be to a remembered one's for it to be the
/// same sub-step again ([`Answers`]): relative to the command, each measured as `|dt| + L |dphi|`
/// with `L` the residual's moment lever (0.01 m), so 25 nm on a 0.25 mm sub-step. Measured on
/// the replay (contact evaluations per motion; mean reading error against the replay with 10x
/// shorter sub-steps, 0.0158 N without `Answers`): 1e-2, 38.2 and 0.0160 N (in a Y+/Y- cycle in
/// the bore the peg returns to within 2.5 um of its pose while the friction anchors have slipped
/// on, so the remembered end is not quite this equilibrium: readings up to 0.22 N off); 1e-3,
/// 38.9 and 0.0158 N; 1e-4, 38.6 and 0.0158 N (4 readings of 4,263 more than 1e-4 N from the
/// secant predictor's alone, the largest 0.07 N); 1e-6, 39.1. With 0.03 mm positioning noise no
/// sub-step is a repeat.
const REPEAT_TOLERANCE: f64 = 1e-4;

/// `|dt| + L |dphi|` of a twist, m.
fn twist_length(t: &Vector6<f64>) -> f64 {
    t.fixed_rows::<3>(0).norm() + MOMENT_SCALE_M * t.fixed_rows::<3>(3).norm()
}

/// One solved sub-step: the `index`-th of its motion, where it started, its command, where it
/// ended.
#[derive(Debug, Clone, Copy)]
struct Answer {
    index: usize,
    from: BodyPose,
    command: Vector6<f64>,
    to: BodyPose,
}

/// The sub-steps solved since the peg was placed, newest first, one per direction and index
/// within a motion: a sub-step that repeats one of them (the same index, command and start pose,
/// within [`REPEAT_TOLERANCE`]) starts where that one ended ([`Answers::start`]).
///
/// Why: a controller in a limit cycle (X+/X-, Z+/Z-, X- X+ Z-: the paper's loop, and most
/// 300-motion failures) commands the same sub-steps from the same poses again and again, and the
/// secant predictor ([`predicted_start`]) has nothing for a reversal: each cycle paid the full
/// Newton solve from the previous equilibrium (12 iterations, 37 contact evaluations for the
/// first sub-step of a reversal, on the replay). Started where the same sub-step ended last
/// time, Newton stops at its first or second evaluation.
///
/// Only repeats, not "the same motion from somewhere else": a sub-step admits more than one
/// frictional equilibrium where the peg can stick or slip off an edge, and Newton finds the one
/// near its start. Starting every reversal from how the peg answered the same motion last time,
/// wherever it was, was measured (docs/EXPERIMENTS.md): the replay 2.6x cheaper and campaigns of
/// the default controller 20 % cheaper, but in campaigns with orientation errors turned pegs on the
/// chamfer edge slipped into equilibria that the same motions with 10x shorter sub-steps do not
/// reach (fz 7.6 N where that path reads 22.8 N); restricted to starts with the same samples in
/// contact it no longer did, but then the default controller's campaigns cost 1 to 5 % more
/// evaluations than without it. From the same pose the remembered end is where the path from
/// there led, so only the start changes: every sub-step still ends at the same tolerance on the
/// same law, with the friction memory of its own start.
#[derive(Debug, Default, Clone)]
pub(crate) struct Answers {
    entries: Vec<Answer>,
}

impl Answers {
    /// Forgets everything (a new trial: the peg was placed).
    pub fn clear(&mut self) {
        self.entries.clear();
    }

    /// Where Newton starts the `index`-th sub-step of a motion (`None`: a half of a halved
    /// sub-step) commanded by `command` from the equilibrium `prev`, `last` the sub-step solved
    /// last: where the same sub-step from the same pose ended before, else the secant
    /// prediction, else `prev`.
    pub fn start(
        &self,
        prev: &BodyPose,
        last: Option<&LastSubstep>,
        index: Option<usize>,
        command: &Vector6<f64>,
    ) -> BodyPose {
        index
            .and_then(|i| self.repeat(prev, i, command))
            .or_else(|| predicted_start(prev, last, command))
            .unwrap_or(*prev)
    }

    /// Where the remembered `index`-th sub-step with this command from this pose ended.
    fn repeat(&self, prev: &BodyPose, index: usize, command: &Vector6<f64>) -> Option<BodyPose> {
        let tolerance = REPEAT_TOLERANCE * twist_length(command);
        self.entries
            .iter()
            .find(|a| {
                a.index == index
                    && twist_length(&(a.command - command)) <= tolerance
                    && twist_length(&twist_between(&a.from, prev)) <= tolerance
            })
            .map(|a| a.to)
    }

    /// Records a solved sub-step: the `index`-th of its motion (`None`: a half of a halved one,
    /// not remembered), commanded by `command`, from `from` to the equilibrium `to`. It replaces
    /// the remembered sub-step of that index and direction, or the oldest when [`ANSWERS_KEPT`]
    /// are kept.
    pub fn remember(&mut self, index: Option<usize>, command: Vector6<f64>, from: &BodyPose, to: &BodyPose) {
        let Some(index) = index else { return };
        let same = self.entries.iter().position(|a| a.index == index && fraction_along(&a.command, &command).is_some());
        match same {
            Some(i) => {
                self.entries.remove(i);
            }
            None if self.entries.len() >= ANSWERS_KEPT => {
                self.entries.pop();
            }
            None => {}
        }
        self.entries.insert(0, Answer { index, from: *from, command, to: *to });
    }
}

/// The twist `(dt, dphi)` that takes `from` to `to` (world frame, rotation about the tip): the
/// inverse of [`apply_twist`] with `alpha = 1`.
pub(crate) fn twist_between(from: &BodyPose, to: &BodyPose) -> Vector6<f64> {
    let dt = to.t - from.t;
    let dphi = (to.q * from.q.inverse()).scaled_axis();
    Vector6::new(dt.x, dt.y, dt.z, dphi.x, dphi.y, dphi.z)
}

/// Buffers of active contacts the solver reuses from one call to the next (no allocation on the
/// hot path once they have grown).
#[derive(Debug, Default)]
pub(crate) struct Workspace {
    /// At the current iterate.
    current: Vec<Active>,
    /// At the full Newton step (its stiffness may become the lookahead).
    full: Vec<Active>,
    /// At a shortened line-search trial.
    trial: Vec<Active>,
    /// At the last shortened trial rejected (its stiffness may become the lookahead).
    rejected: Vec<Active>,
    /// Contact evaluations so far ([`crate::SolverStats::evaluations`]).
    pub evaluations: u64,
}

/// Outcome of one sub-step solve.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Solved {
    pub pose: BodyPose,
    pub converged: bool,
    pub iterations: usize,
    /// Force residual at `pose`, N.
    pub residual_n: f64,
}

/// Damped Newton from `start` for the commanded pose `cmd`, with the friction caps in `memory`
/// held fixed: a minimisation of the total energy, whose gradient is minus the residual wrench.
/// The step solves the symmetric positive definite tangent system, so it always points downhill
/// and an Armijo backtracking line search on the energy always finds a decrease.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve(
    model: &ContactModel,
    holder: &Holder,
    start: &BodyPose,
    cmd: &BodyPose,
    prev: &BodyPose,
    memory: &Memory,
    implicit: bool,
    settings: &Settings,
    ws: &mut Workspace,
) -> Solved {
    let Settings { max_iterations, tolerance_n, .. } = *settings;
    let mut pose = *start;
    let mut res = residual_with_tangent(model, holder, &pose, cmd, prev, memory, implicit, &mut ws.current);
    ws.evaluations += 1;
    // Contact stiffness met just beyond the accepted point of a cut step: added to the next
    // tangent so Newton sees the contacts its step would activate (stiff penalty springs it does
    // not yet touch), instead of proposing the same overlong step again and crawling towards them
    // (see `LOOKAHEAD_BELOW`).
    let mut lookahead = Matrix6::zeros();
    // Phase 1 descends the energy (robust far from equilibrium); the friction law's energy is
    // only consistent with its forces to first order, so once the energy stops decreasing the
    // solver switches, for good, to decreasing the residual norm (one merit per phase: no cycles).
    let mut by_energy = !implicit;
    // The merit phase's nonmonotone reference (the energy phase's Armijo test stays monotone: its
    // descent is what makes it the robust fallback).
    let mut merit_ref = Reference::new(NONMONOTONE_ETA);
    for it in 0..max_iterations {
        if res.converged(tolerance_n) {
            return Solved { pose, converged: true, iterations: it, residual_n: res.force.norm() };
        }
        let rhs = Vector6::new(res.force.x, res.force.y, res.force.z, res.moment.x, res.moment.y, res.moment.z);
        let tangent = res.stiffness + lookahead;
        // The implicit friction cap makes the tangent non-symmetric: LU then.
        let cholesky = if implicit { None } else { tangent.cholesky() };
        let step = match cholesky {
            Some(c) => c.solve(&rhs),
            None => match tangent.lu().solve(&rhs) {
                Some(s) => s,
                None => return Solved { pose, converged: false, iterations: it, residual_n: res.force.norm() },
            },
        };
        if !step.iter().all(|v| v.is_finite()) {
            return Solved { pose, converged: false, iterations: it, residual_n: res.force.norm() };
        }
        let step = settings.bounded(step);
        // Directional derivative of the energy along the step: -r . step (< 0 for SPD K).
        let slope = -rhs.dot(&step);
        let mut alpha = 1.0;
        let mut accepted = None;
        let merit0 = res.merit();
        let reference = if by_energy { merit0 } else { merit_ref.update(merit0) };
        lookahead = Matrix6::zeros();
        for k in 0..MAX_BACKTRACKS {
            let trial = apply_twist(&pose, &step, alpha);
            // The full step's contacts and the last rejected trial's are kept apart: their
            // stiffness may become the lookahead. A trial's tangent is only assembled if it is
            // accepted.
            let actives = if k == 0 { &mut ws.full } else { &mut ws.trial };
            let mut r = residual(model, holder, &trial, cmd, prev, memory, implicit, actives);
            ws.evaluations += 1;
            let ok = if by_energy {
                r.energy_j <= res.energy_j + 1e-4 * alpha * slope.min(0.0)
            } else {
                r.merit() < (1.0 - 1e-4 * alpha) * reference
            };
            if r.energy_j.is_finite() && ok {
                r.add_tangent(holder, &model.stiffness(actives, implicit));
                accepted = Some((trial, r, k));
                break;
            }
            if k > 0 {
                std::mem::swap(&mut ws.trial, &mut ws.rejected);
            }
            alpha *= 0.5;
        }
        // Only when the step had to be cut (a stiff contact in its way): the contacts of the
        // shallowest trial rejected, the one just beyond the point accepted (the full step's when
        // nothing was accepted, or the trial rejected was the full step: then the energy phase
        // hands over to the merit phase at this iterate, or the solve ends).
        if alpha < LOOKAHEAD_BELOW {
            let shallowest = match accepted {
                Some((_, _, k)) if k > 1 => &ws.rejected,
                _ => &ws.full,
            };
            lookahead = model.stiffness(shallowest, implicit);
        }
        match accepted {
            Some((p, r, _)) => {
                pose = p;
                res = r;
            }
            None if by_energy => by_energy = false,
            None => {
                return Solved {
                    pose,
                    converged: res.converged(tolerance_n),
                    iterations: it,
                    residual_n: res.force.norm(),
                };
            }
        }
    }
    let converged = res.converged(tolerance_n);
    Solved { pose, converged, iterations: max_iterations, residual_n: res.force.norm() }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(t: [f64; 3], turn: [f64; 3]) -> BodyPose {
        BodyPose { t: Vector3::from(t), q: UnitQuaternion::from_scaled_axis(Vector3::from(turn)) }
    }

    fn command(c: [f64; 6]) -> Vector6<f64> {
        Vector6::from_column_slice(&c)
    }

    #[test]
    fn a_newton_step_is_bounded_whole_to_half_a_sub_step() {
        let solver = crate::config::SolverConfig::default();
        let settings = Settings::new(&solver);
        assert_eq!(settings.max_step_m, 0.5 * solver.max_substep_m);
        assert_eq!(settings.max_step_rad, 0.5 * solver.max_substep_rad);
        // Within both bounds: unchanged.
        let short = command([1e-5, -2e-5, 3e-5, 1e-4, 0.0, -2e-4]);
        assert_eq!(settings.bounded(short), short);
        // Translation four times too long: the whole step a quarter, its direction kept.
        let long = command([0.0, 0.0, -4.0 * settings.max_step_m, 1e-4, 0.0, 0.0]);
        let b = settings.bounded(long);
        assert!((b - long * 0.25).norm() < 1e-18, "{b:?}");
        assert!((b.fixed_rows::<3>(0).norm() - settings.max_step_m).abs() < 1e-15);
        // Rotation the longer part: bounded by it.
        let turn = command([settings.max_step_m, 0.0, 0.0, 0.0, 3.0 * settings.max_step_rad, 0.0]);
        let b = settings.bounded(turn);
        assert!((b.fixed_rows::<3>(3).norm() - settings.max_step_rad).abs() < 1e-15);
        assert!((b.fixed_rows::<3>(0).norm() - settings.max_step_m / 3.0).abs() < 1e-15);
        // The bound follows the configured sub-step (a finer run has finer Newton steps).
        let fine = Settings::new(&crate::config::SolverConfig { max_substep_m: 2.5e-5, ..solver });
        assert_eq!(fine.max_step_m, 1.25e-5);
        let b = fine.bounded(command([2.5e-5, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert!((b[0] - 1.25e-5).abs() < 1e-20);
    }

    #[test]
    fn the_nonmonotone_reference_is_a_weighted_mean_of_the_merits_never_below_the_current_one() {
        // Monotone (eta = 0): the current merit.
        let mut plain = Reference::new(0.0);
        assert_eq!([4.0, 1.0, 2.0].map(|m| plain.update(m)), [4.0, 1.0, 2.0]);
        // eta = 0.2: C_1 = 4; Q_2 = 1.2, C_2 = (0.2 * 4 + 1) / 1.2 = 1.5; Q_3 = 1.24,
        // C_3 = (0.2 * 1.2 * 1.5 + 0.5) / 1.24 = 0.693...
        let mut r = Reference::new(0.2);
        assert_eq!(r.update(4.0), 4.0);
        assert!((r.update(1.0) - 1.5).abs() < 1e-15);
        assert!((r.update(0.5) - 0.86 / 1.24).abs() < 1e-15);
        // A merit above the mean is its own reference: no step may be accepted uphill of it.
        assert_eq!(r.update(3.0), 3.0);
    }

    #[test]
    fn the_predictor_repeats_the_last_motion_scaled_to_a_command_along_it() {
        let from = pose([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]);
        let prev = pose([1e-5, 0.0, -2e-4], [0.0, 0.0, 2e-3]);
        let last = LastSubstep { from, command: command([0.0, 0.0, -2.5e-4, 0.0, 0.0, 0.0]) };
        // The same command: the peg is predicted to move again as it just did.
        let same = predicted_start(&prev, Some(&last), &command([0.0, 0.0, -2.5e-4, 0.0, 0.0, 0.0])).unwrap();
        assert!((same.t - Vector3::new(2e-5, 0.0, -4e-4)).norm() < 1e-15);
        assert!((same.q.scaled_axis() - Vector3::new(0.0, 0.0, 4e-3)).norm() < 1e-12);
        // Half of it (a halved sub-step): half the motion.
        let half = predicted_start(&prev, Some(&last), &command([0.0, 0.0, -1.25e-4, 0.0, 0.0, 0.0])).unwrap();
        assert!((half.t - Vector3::new(1.5e-5, 0.0, -3e-4)).norm() < 1e-15);
        assert!((half.q.scaled_axis() - Vector3::new(0.0, 0.0, 3e-3)).norm() < 1e-12);
        // The same motion turned by 11 degrees (positioning noise): its projection on the last
        // command is the whole of it, so the whole last motion again.
        let noisy = predicted_start(&prev, Some(&last), &command([5e-5, 0.0, -2.5e-4, 0.0, 0.0, 0.0])).unwrap();
        assert!((noisy.t - same.t).norm() < 1e-15);
        // At just under 30 degrees still predicted, at just over not.
        let turn = |deg: f64| {
            let a = deg.to_radians();
            command([2.5e-4 * a.sin(), 0.0, -2.5e-4 * a.cos(), 0.0, 0.0, 0.0])
        };
        assert!(predicted_start(&prev, Some(&last), &turn(29.9)).is_some_and(|p| p != prev));
        assert_eq!(predicted_start(&prev, Some(&last), &turn(30.1)), None);
    }

    #[test]
    fn the_secant_predictor_has_nothing_for_another_direction() {
        let from = pose([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]);
        let prev = pose([1e-5, 0.0, -2e-4], [0.0, 0.0, 2e-3]);
        let down = command([0.0, 0.0, -2.5e-4, 0.0, 0.0, 0.0]);
        let last = LastSubstep { from, command: down };
        for other in [
            command([2.5e-4, 0.0, 0.0, 0.0, 0.0, 0.0]),     // another direction
            command([0.0, 0.0, 2.5e-4, 0.0, 0.0, 0.0]),     // the reverse
            command([2.5e-4, 0.0, -2.5e-4, 0.0, 0.0, 0.0]), // turned by 45 degrees
            command([0.0, 0.0, 0.0, 0.0, 0.0, 4.4e-3]),     // a rotation after a translation
            command([0.0; 6]),                              // no motion (settling)
        ] {
            assert_eq!(predicted_start(&prev, Some(&last), &other), None, "{other:?}");
        }
        assert_eq!(predicted_start(&prev, None, &down), None, "no history after the peg is placed");
        let still = LastSubstep { from, command: command([0.0; 6]) };
        assert_eq!(predicted_start(&prev, Some(&still), &down), None);
    }

    fn close(a: &BodyPose, b: &BodyPose) -> bool {
        twist_length(&twist_between(a, b)) < 1e-15
    }

    #[test]
    fn a_repeated_sub_step_starts_where_it_ended_last_time() {
        let x_plus = command([2.5e-4, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let x_minus = -x_plus;
        let a = pose([0.0, 0.0, -1e-3], [0.0, 0.0, 0.0]);
        let b = pose([2e-4, 0.0, -1e-3], [0.0, 1e-3, 0.0]);
        let mut answers = Answers::default();
        let last = LastSubstep { from: a, command: x_plus };
        // Nothing remembered: the secant predictor (here: X- does not continue X+, so where the
        // peg is).
        assert_eq!(answers.start(&b, Some(&last), Some(0), &x_minus), b);
        answers.remember(Some(0), x_minus, &b, &a);
        // The same sub-step from the same pose: where it ended.
        assert!(close(&answers.start(&b, Some(&last), Some(0), &x_minus), &a));
        // From a pose 10 nm away (4e-5 of the command): still the same sub-step.
        let near = pose([2.0001e-4, 0.0, -1e-3], [0.0, 1e-3, 0.0]);
        assert!(close(&answers.start(&near, Some(&last), Some(0), &x_minus), &a));
        // From 100 nm away (4e-4), another index, a half of a halved sub-step, or a command 4e-4
        // off: not a repeat.
        let far = pose([2.001e-4, 0.0, -1e-3], [0.0, 1e-3, 0.0]);
        assert_eq!(answers.start(&far, Some(&last), Some(0), &x_minus), far);
        // Turned by 1e-5 rad (0.1 um at the 0.01 m lever, 4e-4 of the command): not a repeat either.
        let turned = pose([2e-4, 0.0, -1e-3], [0.0, 1.01e-3, 0.0]);
        assert_eq!(answers.start(&turned, Some(&last), Some(0), &x_minus), turned);
        assert_eq!(answers.start(&b, Some(&last), Some(1), &x_minus), b);
        assert_eq!(answers.start(&b, Some(&last), None, &x_minus), b);
        let bent = command([-2.5e-4, 1e-7, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(answers.start(&b, Some(&last), Some(0), &bent), b);
        // A new trial forgets.
        answers.clear();
        assert_eq!(answers.start(&b, Some(&last), Some(0), &x_minus), b);
    }

    #[test]
    fn a_repeat_comes_before_the_secant_prediction() {
        let down = command([0.0, 0.0, -2.5e-4, 0.0, 0.0, 0.0]);
        let p0 = pose([0.0, 0.0, -1e-3], [0.0, 0.0, 0.0]);
        let p1 = pose([0.0, 0.0, -1.2e-3], [0.0, 2e-4, 0.0]);
        let p2 = pose([1e-5, 0.0, -1.3e-3], [0.0, 6e-4, 0.0]);
        let mut answers = Answers::default();
        let last = LastSubstep { from: p0, command: down };
        // The secant predictor would move the peg on as the last sub-step did...
        let secant = predicted_start(&p1, Some(&last), &down).unwrap();
        assert!(!close(&secant, &p2));
        assert!(close(&answers.start(&p1, Some(&last), Some(1), &down), &secant));
        // ...but this sub-step from p1 was solved before and ended at p2.
        answers.remember(Some(1), down, &p1, &p2);
        assert!(close(&answers.start(&p1, Some(&last), Some(1), &down), &p2));
    }

    #[test]
    fn answers_keep_one_per_direction_and_index_and_forget_the_oldest() {
        let from = pose([0.0, 0.0, -1e-3], [0.0, 0.0, 0.0]);
        let axis = |i: usize| {
            let mut c = [0.0; 6];
            c[i % 6] = if i < 6 { 2.5e-4 } else { -2.5e-4 };
            command(c)
        };
        let moved = |d: f64| pose([d, 0.0, -1e-3], [0.0, 0.0, 0.0]);
        let mut answers = Answers::default();
        // The same direction and index twice: the newer replaces the older.
        answers.remember(Some(0), axis(0), &from, &moved(1e-5));
        answers.remember(Some(0), axis(0), &from, &moved(2e-5));
        assert_eq!(answers.entries.len(), 1);
        assert!(close(&answers.start(&from, None, Some(0), &axis(0)), &moved(2e-5)));
        // Twelve directions and then a thirteenth sub-step: the oldest (the first direction) goes.
        for i in 1..12 {
            answers.remember(Some(0), axis(i), &from, &moved(1e-6 * i as f64));
        }
        assert_eq!(answers.entries.len(), ANSWERS_KEPT);
        answers.remember(Some(1), axis(1), &from, &moved(3e-5));
        assert_eq!(answers.entries.len(), ANSWERS_KEPT);
        assert_eq!(answers.start(&from, None, Some(0), &axis(0)), from, "the oldest was forgotten");
        assert!(close(&answers.start(&from, None, Some(0), &axis(1)), &moved(1e-6)));
    }
}
