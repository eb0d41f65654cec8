//! Decision policies: what to do next from the reading and this insertion's history, and what to
//! learn from the outcome of a motion.
//!
//! The insertion loop ([`crate::controller`]) owns everything that is not a decision: reading the
//! sensor, the error zone, the end condition, limit-cycle detection and recovery, the trace and
//! the timing. A [`Policy`] only answers two questions per step:
//!
//! 1. [`Policy::decide`]: which primitive motion, at which fraction of the primitive step;
//! 2. [`Policy::learn`]: given the readings before and after that motion, what (if anything) to
//!    learn, through the pattern-motion selection module ([`crate::selection`], eq. 1).
//!
//! Two policies share the knowledge base ([`Knowledge`]):
//!
//! - [`PaperNnc`] is the paper's NNC (section 6.1, Fig. 8): the network's first choice, every pair
//!   eq. (1) accepts learned. `configs/paper.toml`.
//! - [`ExploringNnc`] is the default controller. It keeps the paper's network and selection rule
//!   and adds what a blindfolded person does when a move does not work:
//!   - **ranked alternatives instead of revisits**: the network ranks every motion by its best
//!     category's choice value ([`Knowledge::rank`]); a motion that would bring the arm back to a
//!     commanded pose already visited in this insertion (the Z+ that undoes a Z-, the X- that undoes
//!     an X+) is skipped for the next-ranked one. The skipped move costs nothing: it is never
//!     executed. What the next-ranked motion then achieves is learned by eq. (1) like any other
//!     motion, so a contact the PKB answered wrongly gets the answer that worked. Only these
//!     alternatives are offered for learning (`policy.learn = "alternatives"`): the network's own
//!     motion made at a bisected size is not new knowledge, since the size that finished one
//!     trial's alignment depends on where that trial's hole was, which the reading does not tell;
//!   - **refined steps**: a lateral or angular motion that reverses the previous one on its axis
//!     is made at half that one's size (down to `min_step_fraction`): with 0.5 mm steps against
//!     0.1 mm clearance a reversal says the target lies between the two poses, and halving is
//!     bisection. Full steps return after `refine_reset_z_steps` consecutive Z- steps;
//!   - **sliding along walls**: in contact, a reading whose load is mostly lateral with a small
//!     axial part (`policy.slide_axial_ratio`: |fz| below half the lateral load, the slope of a
//!     near-vertical contact normal) is a wall, and a peg pressed against a wall slides down it:
//!     the policy inserts instead of making the lateral step the PKB answers it with (with the
//!     robot's 0.03 mm positioning noise those steps were nearly half of the PKB alone's alignment
//!     motions, and bought nothing);
//!   - **turning with a twist**: in contact, a mostly axial reading (|fz| at least the lateral
//!     load) with a moment about the insertion axis of at least `policy.twist_moment_nm` is a
//!     peg turned about its axis and standing on the chamfer with its corners; the chamfer's push
//!     on them is a moment back toward the hole's orientation, so the policy turns with it (Rz+
//!     for mz > 0) instead of the Z+ the PKB answers it with. Like sliding, a compliance the
//!     reading alone asks for, never learned (no category);
//!   - **turning with the felt moment**: a rotation taken as a ranked alternative of the PKB turns
//!     the way the moment about its axis in the last contact reading pushes (`policy.
//!     turn_with_moment_nm`, the smallest moment that counts), as the PKB's own rotations answer a
//!     moment of their sign. The alternative after a lift is chosen in free space, where the
//!     reading holds no moment and the ranking's order alone would pick the sign: repeated, that
//!     drifts a turned peg further from the hole's orientation;
//!   - **confidence pruning** (Carpenter & Tan's confidence factors, measured on-line): each
//!     category counts recalls followed by a lower F (helped) and by an F at least as high
//!     (misled); a learned category that misled at least `prune_min_failures` times and more often
//!     than it helped is skipped by the ranking. PKB categories are never pruned.
//!
//! Neither policy sees the cell's ground truth: only readings, its own commanded motions and its
//! knowledge. The commanded pose the exploring policy remembers is the robot's own proprioception
//! (the sum of the increments it commanded), not the hole's position.

use crate::config::{LearnRule, NncConfig, PolicyKind};
use crate::controller::InsertionMeta;
use crate::knowledge::{Knowledge, KnowledgeError};
use crate::pattern::Pattern;
use crate::selection::{self, Verdict};
use blindfold_core::record::{PatternRecord, Provenance};
use blindfold_core::{Axis, PoseIncrement, PrimitiveMotion, Wrench};
use std::borrow::BorrowMut;
use std::collections::HashMap;

/// One reading as the controller uses it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// The wrench, tared if configured, moments about the TCP (N, N m).
    pub wrench: Wrench,
    /// F of eq. (2), N-equivalent.
    pub force_n: f64,
    /// The scaled pattern in [0, 1]^6.
    pub pattern: Pattern,
}

/// Where the insertion stands, as the loop tracks it (nothing here comes from the cell's ground
/// truth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepContext {
    /// Step number in this insertion, 0-based.
    pub step: usize,
    /// The commanded pose relative to the approach pose: the sum of the increments commanded so
    /// far, `[x, y, z]` in m and `[rx, ry, rz]` in rad.
    pub commanded: [f64; 6],
    /// Net descent: Z- steps minus Z+ steps.
    pub net_descent: i64,
}

/// A decision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Action {
    /// The primitive motion.
    pub motion: PrimitiveMotion,
    /// Fraction of the primitive step, in (0, 1] (1 for the paper's NNC).
    pub step_fraction: f64,
    /// The ARTa category whose prediction this is.
    pub category: Option<usize>,
    /// Rank of the motion in the network's ranking (0 = the network's first choice).
    pub rank: usize,
    /// The step was refined by the policy's bisection (smaller than the network's recall says).
    pub refined: bool,
    /// A free Cartesian increment to command instead of the primitive (`None` for the NNC
    /// policies). A policy that is not bound to the twelve primitives (the spiral-search
    /// baseline, [`crate::spiral`]) sets it, and sets `motion` to the primitive the increment is
    /// booked as in the record: one free increment is one motion, like one primitive, and the
    /// loop's net descent follows its commanded Z (see [`crate::controller`]).
    pub free: Option<PoseIncrement>,
}

impl Action {
    /// The network's own prediction, at the whole primitive step (the paper's NNC).
    pub fn first_choice(r: crate::network::Recall) -> Self {
        Action { motion: r.motion, step_fraction: 1.0, category: Some(r.category), rank: 0, refined: false, free: None }
    }

    /// The increment to command, SI: the free increment if there is one, else the primitive
    /// at `step_fraction`.
    pub fn increment(&self, steps: &blindfold_core::StepSizes) -> PoseIncrement {
        if let Some(free) = self.free {
            return free;
        }
        let inc = self.motion.increment(steps);
        if self.step_fraction == 1.0 { inc } else { inc.scaled(self.step_fraction) }
    }
}

/// What happened after a motion: the input of [`Policy::learn`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition<'a> {
    /// The reading the decision was made on.
    pub before: &'a Observation,
    /// The decision, as executed.
    pub action: &'a Action,
    /// The reading after the motion.
    pub after: &'a Observation,
    /// Where the insertion stood when deciding.
    pub context: &'a StepContext,
}

/// What [`Policy::learn`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct Learned {
    /// The selection module's verdict.
    pub verdict: Verdict,
    /// The pair learned, if any.
    pub pair: Option<PatternRecord>,
}

/// A failure of a policy (the network rejected an input).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PolicyError {
    /// The knowledge base failed.
    #[error(transparent)]
    Knowledge(#[from] KnowledgeError),
    /// A search policy covered its whole search area without finding the hole. Not a fault:
    /// the loop ends the insertion with [`blindfold_core::record::Outcome::SearchExhausted`].
    #[error("hole not found within the search radius of {:.2} mm", radius_m * 1e3)]
    SearchExhausted {
        /// The radius covered, m.
        radius_m: f64,
    },
}

/// A decision policy for the insertion loop (see the module docs).
pub trait Policy {
    /// A short name for records (`paper`, `exploring`).
    fn name(&self) -> &'static str;
    /// A new insertion starts: forget per-insertion state.
    fn begin(&mut self, meta: &InsertionMeta);
    /// The motion to make from `obs`.
    fn decide(&mut self, obs: &Observation, ctx: &StepContext) -> Result<Action, PolicyError>;
    /// Learn from the outcome of a motion (the selection module decides whether anything is).
    fn learn(&mut self, t: &Transition<'_>) -> Result<Learned, PolicyError>;
    /// The loop lifted the arm to recover (limit cycle or error zone): per-insertion memory of
    /// the poses near the contact may be forgotten.
    fn recovered(&mut self) {}
    /// The knowledge base the policy decides with and learns into, if it has one (both policies
    /// here do): for inspection and saving while the policy holds it.
    fn knowledge(&self) -> Option<&Knowledge> {
        None
    }
}

/// The policy `cfg` names, over `knowledge` (borrowed for the policy's lifetime: the caller keeps
/// it, as [`crate::Controller::insert`] does).
pub fn for_config<'k>(cfg: &NncConfig, knowledge: &'k mut Knowledge) -> Box<dyn Policy + 'k> {
    match cfg.policy().kind {
        PolicyKind::Paper => Box::new(PaperNnc::new(*cfg, knowledge)),
        PolicyKind::Exploring => Box::new(ExploringNnc::new(*cfg, knowledge)),
    }
}

/// The policy `cfg` names, owning `knowledge`: for a caller that keeps the policy across
/// insertions and drives it step by step (the Python bindings). [`Policy::knowledge`] gives the
/// knowledge back for inspection. `Send + Sync`: the policy can live in an object shared across
/// threads (the bindings' policy object must be).
pub fn owned_for_config(cfg: &NncConfig, knowledge: Knowledge) -> Box<dyn Policy + Send + Sync> {
    match cfg.policy().kind {
        PolicyKind::Paper => Box::new(PaperNnc::new(*cfg, knowledge)),
        PolicyKind::Exploring => Box::new(ExploringNnc::new(*cfg, knowledge)),
    }
}

/// Trains the pair if the selection module says so (shared by both policies).
fn select_and_learn(
    cfg: &NncConfig,
    knowledge: &mut Knowledge,
    meta: &InsertionMeta,
    t: &Transition<'_>,
    offered: bool,
) -> Result<Learned, PolicyError> {
    let sel = cfg.selection();
    let motion = t.action.motion;
    let mut verdict = selection::classify(sel, t.before.force_n, t.after.force_n, motion, meta.learning);
    if verdict == Verdict::Learn && !offered {
        verdict = Verdict::NotACorrection;
    }
    let mut pair = None;
    if verdict == Verdict::Learn {
        let provenance = Provenance::Learned { insertion: meta.index, geometry: meta.geometry, step: t.context.step };
        let fraction = t.action.step_fraction;
        let depth = Some(t.context.net_descent);
        let trained = knowledge.learn_sized(t.before.pattern, motion, fraction, depth, provenance.clone())?;
        if trained.category.is_some() {
            pair = Some(PatternRecord {
                pattern: t.before.pattern,
                motion,
                step_fraction: fraction,
                depth_steps: depth,
                provenance,
            });
        }
    }
    Ok(Learned { verdict, pair })
}

/// The paper's NNC (section 6.1): the network's first choice at full step; learn what eq. (1)
/// accepts.
///
/// `K` is how the policy holds its knowledge: `&mut Knowledge` to borrow the caller's
/// ([`for_config`]), `Knowledge` to own it ([`owned_for_config`]).
#[derive(Debug)]
pub struct PaperNnc<K: BorrowMut<Knowledge>> {
    cfg: NncConfig,
    knowledge: K,
    meta: Option<InsertionMeta>,
}

impl<K: BorrowMut<Knowledge>> PaperNnc<K> {
    /// Over `knowledge`, with `cfg`'s selection thresholds.
    pub fn new(cfg: NncConfig, knowledge: K) -> Self {
        PaperNnc { cfg, knowledge, meta: None }
    }

    /// The knowledge base.
    pub fn knowledge(&self) -> &Knowledge {
        self.knowledge.borrow()
    }

    /// Gives the knowledge back (owned, or the borrow).
    pub fn into_knowledge(self) -> K {
        self.knowledge
    }
}

fn meta_or_default(meta: &Option<InsertionMeta>) -> InsertionMeta {
    meta.unwrap_or(InsertionMeta { index: 0, geometry: blindfold_core::Geometry::Circular, learning: false, seed: 0 })
}

impl<K: BorrowMut<Knowledge>> Policy for PaperNnc<K> {
    fn name(&self) -> &'static str {
        "paper"
    }

    fn begin(&mut self, meta: &InsertionMeta) {
        self.meta = Some(*meta);
    }

    fn decide(&mut self, obs: &Observation, _ctx: &StepContext) -> Result<Action, PolicyError> {
        let r = self.knowledge.borrow().predict(&obs.pattern)?;
        Ok(Action::first_choice(r))
    }

    fn learn(&mut self, t: &Transition<'_>) -> Result<Learned, PolicyError> {
        let meta = meta_or_default(&self.meta);
        select_and_learn(&self.cfg, self.knowledge.borrow_mut(), &meta, t, true)
    }

    fn knowledge(&self) -> Option<&Knowledge> {
        Some(self.knowledge.borrow())
    }
}

/// A commanded pose quantised to 1 µm / 1 µrad, so that increments summed in a different order
/// compare equal.
type PoseKey = [i64; 6];

fn key(p: &[f64; 6]) -> PoseKey {
    p.map(|v| (v * 1e6).round() as i64)
}

/// The default controller (see the module docs).
///
/// `K` is how the policy holds its knowledge, as for [`PaperNnc`].
#[derive(Debug)]
pub struct ExploringNnc<K: BorrowMut<Knowledge>> {
    cfg: NncConfig,
    knowledge: K,
    meta: Option<InsertionMeta>,
    /// Commanded poses visited in this insertion (since the last recovery).
    visited: HashMap<PoseKey, u32>,
    /// Per axis: sign of the last motion along it and the fraction it was made at.
    last: [Option<(PrimitiveMotion, f64)>; 6],
    /// Consecutive Z- steps.
    descending: usize,
    /// The moments `[mx, my, mz]` (N m) of the last reading in contact in this insertion (since
    /// the last recovery).
    felt: [f64; 3],
}

impl<K: BorrowMut<Knowledge>> ExploringNnc<K> {
    /// Over `knowledge`, with `cfg`'s policy settings.
    pub fn new(cfg: NncConfig, knowledge: K) -> Self {
        ExploringNnc {
            cfg,
            knowledge,
            meta: None,
            visited: HashMap::new(),
            last: [None; 6],
            descending: 0,
            felt: [0.0; 3],
        }
    }

    /// The knowledge base.
    pub fn knowledge(&self) -> &Knowledge {
        self.knowledge.borrow()
    }

    /// Gives the knowledge back (owned, or the borrow).
    pub fn into_knowledge(self) -> K {
        self.knowledge
    }

    /// Whether the reading is a wall to slide along (`policy.slide_axial_ratio`): in contact, the
    /// lateral force carrying at least half of F (a push, not a turn: a reading dominated by its
    /// moments is the network's to answer), and an axial load |fz| less than that fraction of the
    /// lateral load. Then the policy inserts (Z-) instead of asking the network.
    ///
    /// Why: the load a contact puts on the peg lies within the friction cone about the contact's
    /// normal, so |fz| / |f_lateral| tells the normal's slope: about the friction coefficient (0.3)
    /// against the bore's vertical wall, about 1 on the 45-degree chamfer, large on the top face
    /// or in a jam. In the bore the holder presses the peg against the wall wherever the arm's
    /// command drifts from the hole's axis, and the PKB answered every such reading with a
    /// lateral step (as it was taught to: the pattern is a lateral push); but a peg against a
    /// vertical wall slides down it, so those steps bought nothing. Measured with the PKB alone on
    /// the training seeds 201-203 (late alignment motions, every trial inserted in all cells):
    /// clean 4.76 -> 4.16, with 0.03 mm positioning noise 7.38 -> 4.00 (the floor of the offsets is
    /// 4.1), `--max-rz-deg 2` 10.84 -> 9.87, at 0.5; at 0.3 (the friction coefficient itself, so
    /// wall readings sit on the threshold) 4.76 / 7.33 / 11.71; at 0.8 4.13 / 3.98 / 9.60. The
    /// error zone and the loop's force limits still watch every step: pressing harder into a jam
    /// raises fz above the ratio, and the network answers again. It uses only the reading. (The
    /// PKB's own X and Y patterns, taught against the bore's wall, are such readings: the network
    /// keeps answering them where they are not, in the chamfer, where fz is as large as the lateral
    /// load.) The half-of-F condition changed none of 3,600 held-out insertions; it keeps a pure
    /// moment with small forces (a PKB Rz pattern) with the network.
    fn slides(&self, obs: &Observation) -> bool {
        let ratio = self.cfg.policy().slide_axial_ratio;
        let w = &obs.wrench;
        let lateral_n = w.fx_n.hypot(w.fy_n);
        ratio > 0.0
            && obs.force_n >= self.cfg.selection().free_space_threshold_n
            && lateral_n >= 0.5 * obs.force_n
            && w.fz_n.abs() < ratio * lateral_n
    }

    /// The turn about the insertion axis the reading asks for (`policy.twist_moment_nm`), if any:
    /// in contact, with an axial load |fz| at least as large as the lateral one (the peg stands on
    /// the chamfer or the rim: on the 45-degree chamfer the two are about equal, against the
    /// bore's wall |fz| is the friction, a third of the lateral load, and a wall is for
    /// [`Self::slides`]), and a moment |mz| of at least the threshold, turn the way mz pushes.
    ///
    /// Why: a peg turned about its axis lands on the chamfer with its corners, and the chamfer
    /// pushes each corner back toward the hole's orientation: the moment about the axis is the
    /// restoring one, so turning with it is complying with the contact, as sliding down a wall is
    /// (a discrete accommodation, the way a remote-centre compliance lets a part rotate into a
    /// chamfer). The PKB answers these readings with Z+ (its Rz patterns are a pure moment with
    /// small forces, taught in the bore; a large fz resembles the top face), and the ranked
    /// alternatives after it tried tilts and lateral steps first. Measured over the contact
    /// readings of the PKB alone with `--max-rz-deg 2` on the training seeds 201-203 (clean):
    /// wherever the peg was turned by a quarter step or more and |mz| >= 0.03 N m, turning with mz
    /// reduced the error in every one of 1,635 readings, never the other way. It uses only the
    /// reading. A turn that would return to a commanded pose already visited in this insertion is
    /// not made (the network answers instead): the policy does not oscillate about the hole's
    /// orientation where the moment changes sign.
    fn twists(&self, obs: &Observation) -> Option<PrimitiveMotion> {
        let threshold_nm = self.cfg.policy().twist_moment_nm;
        let w = &obs.wrench;
        let lateral_n = w.fx_n.hypot(w.fy_n);
        let twist = threshold_nm > 0.0
            && obs.force_n >= self.cfg.selection().free_space_threshold_n
            && w.fz_n.abs() >= lateral_n
            && w.mz_nm.abs() >= threshold_nm;
        twist.then_some(if w.mz_nm > 0.0 { PrimitiveMotion::RzPlus } else { PrimitiveMotion::RzMinus })
    }

    /// How often this insertion (since the last recovery) has visited the commanded pose `action`
    /// leads to.
    fn visits(&self, action: &Action, ctx: &StepContext) -> u32 {
        let inc = action.increment(self.cfg.steps()).components();
        let mut next = ctx.commanded;
        for (n, d) in next.iter_mut().zip(inc) {
            *n += d;
        }
        self.visited.get(&key(&next)).copied().unwrap_or(0)
    }

    /// The step fraction `motion` would be made at now by the bisection of reversed steps
    /// (`policy.refine_steps`): half the last step along its axis when that step went the other
    /// way (down to `policy.min_step_fraction`), the last step's fraction when it went the same
    /// way, a whole step along Z, after `refine_reset_z_steps` Z- steps, or with refinement off.
    pub fn step_fraction(&self, motion: PrimitiveMotion) -> f64 {
        let p = self.cfg.policy();
        let axis = motion.axis();
        match self.last[axis.index()] {
            _ if !p.refine_steps || matches!(axis, Axis::Z) => 1.0,
            _ if !p.refine_angular && !axis.is_linear() => 1.0,
            Some((prev, f)) if prev == motion.opposite() => (f * 0.5).max(p.min_step_fraction),
            Some((_, f)) => f,
            None => 1.0,
        }
    }
}

impl<K: BorrowMut<Knowledge>> Policy for ExploringNnc<K> {
    fn name(&self) -> &'static str {
        "exploring"
    }

    fn begin(&mut self, meta: &InsertionMeta) {
        self.meta = Some(*meta);
        self.visited.clear();
        self.visited.insert(key(&[0.0; 6]), 1);
        self.last = [None; 6];
        self.descending = 0;
        self.felt = [0.0; 3];
    }

    fn decide(&mut self, obs: &Observation, ctx: &StepContext) -> Result<Action, PolicyError> {
        let p = *self.cfg.policy();
        let in_contact = obs.force_n >= self.cfg.selection().free_space_threshold_n;
        if in_contact {
            let w = &obs.wrench;
            self.felt = [w.mx_nm, w.my_nm, w.mz_nm];
        }
        // The reflexes the reading alone asks for: slide down a wall, turn with a twist. Neither
        // is a network decision (no category, rank 0), so neither is learned.
        let reflex =
            |motion| Action { motion, step_fraction: 1.0, category: None, rank: 0, refined: false, free: None };
        if self.slides(obs) {
            return Ok(reflex(PrimitiveMotion::ZMinus));
        }
        if let Some(turn) = self.twists(obs).map(reflex)
            && self.visits(&turn, ctx) == 0
        {
            return Ok(turn);
        }
        let kb: &Knowledge = self.knowledge.borrow();
        // A learned category is recalled only where it could have been learned: in contact (eq. 1
        // never learns in free space, so a free-space reading is the PKB's to answer) and within
        // `recall_depth_window` net descent steps (the robot's own count) of the depth that earned
        // it (0 = anywhere).
        let near = |j: usize| match (p.recall_depth_window, kb.depth_steps(j)) {
            _ if kb.is_pkb_category(j) => true,
            _ if !in_contact => false,
            (0, _) | (_, None) => true,
            (w, Some(d)) => (d - ctx.net_descent).unsigned_abs() <= w as u64,
        };
        // And only where the load along its motion's axis has the sign it had when the pair was
        // earned (PKB categories answer every reading, as in the paper).
        let input = kb.input().encode(&obs.pattern);
        let signed = |j: usize, m: PrimitiveMotion| {
            !p.recall_sign_check || kb.is_pkb_category(j) || kb.load_sign_agrees_input(j, m, &input)
        };
        let ranking = kb.rank(&obs.pattern, |j, m| {
            near(j) && signed(j, m) && (!p.prune_misleading || !kb.is_pruned(j, p.prune_min_failures))
        });
        // The ranked motions on the stack (at most twelve): a decision allocates nothing.
        let mut ranked = [(0.0, 0usize, PrimitiveMotion::ZPlus); 12];
        let mut len = 0;
        for &m in &PrimitiveMotion::ALL {
            if let Some((t, j)) = ranking[m.index()] {
                ranked[len] = (t, j, m);
                len += 1;
            }
        }
        let order = &mut ranked[..len];
        if order.is_empty() {
            // Every category pruned or unmapped: the plain prediction (PKB categories are never
            // pruned, so this is a network without any, which predict reports as an error).
            let r = kb.predict(&obs.pattern)?;
            return Ok(Action::first_choice(r));
        }
        // Highest choice first; ties to the lower category, as prediction does.
        // (No two entries share a category, so the order is total and an unstable sort gives it.)
        order.sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let mut fallback = None;
        for (rank, &(_, category, motion)) in order.iter().enumerate() {
            // An explored rotation (a ranked PKB alternative; a learned pair has its own sign
            // check) turns the way the moment felt in contact about its axis pushes: the PKB's
            // rotations answer a moment of their own sign, and a free-space reading after a lift
            // says nothing about which way to turn.
            // (Against the motion's sign by at least the threshold: `m * sign <= -threshold`.)
            let a = motion.axis();
            let against = !a.is_linear()
                && rank > 0
                && p.turn_with_moment_nm > 0.0
                && kb.is_pkb_category(category)
                && self.felt[a.index() - 3] * motion.sign().factor() <= -p.turn_with_moment_nm;
            let (motion, category) = if against {
                let o = motion.opposite();
                (o, ranking[o.index()].map_or(category, |(_, j)| j))
            } else {
                (motion, category)
            };
            // Never explore *into* a load: Z- in contact only as the network's own first choice
            // (pressing harder where the network said otherwise is how sensors and parts break).
            if rank > 0 && in_contact && motion == PrimitiveMotion::ZMinus {
                continue;
            }
            // The smaller of the bisection's step and the one the category was learned with.
            let bisection = self.step_fraction(motion);
            let recalled = if p.recall_step_fraction { kb.step_fraction(category) } else { 1.0 };
            let step_fraction = bisection.min(recalled);
            let refined = bisection < recalled;
            let action = Action { motion, step_fraction, category: Some(category), rank, refined, free: None };
            if !p.avoid_revisits {
                return Ok(action);
            }
            let visits = self.visits(&action, ctx);
            if visits == 0 {
                return Ok(action);
            }
            // Every candidate revisits: the least-visited one (the loop's limit-cycle detector
            // takes over if that keeps happening).
            if fallback.is_none_or(|(v, _)| visits < v) {
                fallback = Some((visits, action));
            }
        }
        match fallback {
            Some((_, action)) => Ok(action),
            // Only Z- was left, in contact: lift instead (a revisit the loop's detector counts).
            None => Ok(Action {
                motion: PrimitiveMotion::ZPlus,
                step_fraction: 1.0,
                category: None,
                rank: order.len(),
                refined: false,
                free: None,
            }),
        }
    }

    fn learn(&mut self, t: &Transition<'_>) -> Result<Learned, PolicyError> {
        let meta = meta_or_default(&self.meta);
        let a = t.action;
        // Proprioception: where the command went, how the axis was last moved.
        let inc = a.increment(self.cfg.steps()).components();
        let mut next = t.context.commanded;
        for (n, d) in next.iter_mut().zip(inc) {
            *n += d;
        }
        *self.visited.entry(key(&next)).or_insert(0) += 1;
        if a.motion == PrimitiveMotion::ZMinus {
            self.descending += 1;
            if self.descending >= self.cfg.policy().refine_reset_z_steps {
                self.last = [None; 6];
            }
        } else {
            self.descending = 0;
        }
        if a.motion.is_alignment() && !a.motion.is_insertion_axis() {
            self.last[a.motion.axis().index()] = Some((a.motion, a.step_fraction));
        }
        // Confidence: did the recalled motion lower F? Only in contact (in free space every
        // motion "works").
        let in_contact = t.before.force_n >= self.cfg.selection().free_space_threshold_n;
        if let (Some(j), true) = (a.category, in_contact && a.motion.is_alignment()) {
            let helped = t.after.force_n < self.cfg.policy().prune_confirm_ratio * t.before.force_n;
            self.knowledge.borrow_mut().record_recall(j, helped);
        }
        // What is offered for learning: every pair (eq1); a motion other than the network's first
        // choice (alternatives, the default); or those and its choice at a size the bisection
        // found (corrections). The size is kept with the pair; `recall_step_fraction` recalls it.
        let offered = match self.cfg.policy().learn {
            LearnRule::Eq1 => true,
            LearnRule::Corrections => a.rank > 0 || a.refined,
            LearnRule::Alternatives => a.rank > 0,
        };
        select_and_learn(&self.cfg, self.knowledge.borrow_mut(), &meta, t, offered)
    }

    fn recovered(&mut self) {
        // After a lift the arm comes back down along new poses; refined steps restart at full size.
        self.last = [None; 6];
        self.descending = 0;
        self.felt = [0.0; 3];
    }

    fn knowledge(&self) -> Option<&Knowledge> {
        Some(self.knowledge.borrow())
    }
}
