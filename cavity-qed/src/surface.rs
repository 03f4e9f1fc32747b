//! The coefficients as a smooth function of the coupling g *and* the drive n over the
//! whole declared range 0 ≤ n ≤ [`MAX_DRIVE`], so the drive can be a continuous input.
//!
//! ## The interpolant
//! A [`CoefficientSurface`] holds one [`CoefficientTable`] (piecewise cubic Hermite in g)
//! at each of [`NODES`] drive nodes, and interpolates between them with a local Lagrange
//! polynomial of degree [`STENCIL`] − 1 through the [`STENCIL`] nodes around the drive.
//! Three choices make it converge fast, all measured (README, "The drive as a continuous
//! input"):
//!
//! - **Scaled quantities.** The steady state is analytic in ε, and the model's phase
//!   symmetry (a, σ → −a, −σ with ε → −ε) makes ⟨X⟩, D̃, β̃, ⟨σ†σ⟩, |⟨a⟩|², ⟨a†a⟩ and U even
//!   in ε and ⟨a⟩ odd. So q/n and ⟨a⟩/√n are analytic functions of n = (ε/κ)² with finite
//!   limits at n = 0. Those are interpolated, then multiplied back by n or √n: the
//!   relative error stays uniform down to n → 0, and n = 0 gives exactly zero. (Plain q
//!   missed by tens of percent at n ≈ 1e-4; ⟨a⟩ has a √n branch point there.)
//! - **A graded grid.** The nearest singularities of q/n in the complex n plane sit at a
//!   distance that grows with n (saturation), so the nodes are uniform in
//!   u = ln(1 + n/[`GRID_SCALE`]): dense near 0, sparse at high drive (the example
//!   `drive_grid` measures the alternatives). 32 intervals to n = 5 with a degree-7
//!   stencil gave, at 80 off-node drives × 12 couplings, ≤ 2.9e-9
//!   for ⟨X⟩, ⟨σ†σ⟩, ⟨a⟩, ≤ 1.8e-8 for D̃ and |⟨a⟩|², 9.4e-7 for β̃ (at n ≈ 4.8), each
//!   relative to its largest magnitude over g at that drive. Interpolating in n itself
//!   instead of u was 270–2300× worse at the top of the range.
//! - **The paper's levels as nodes.** The grid node nearest each of [`pinned_levels`]
//!   (0.05, 0.15, 0.3, 0.6, and the same read at the probe frequency: 1.56, 4.67, 9.35,
//!   18.7) is moved onto it. At a node the table of that drive is used
//!   unchanged, so these drives give bit for bit the results of the former one-table-per-
//!   drive plant. Moving the nodes changed the measured errors by less than 1 %.
//!   The lowest node is [`LOWEST_NODE`], not 0 (q/n has no table at n = 0); below it the
//!   stencil extrapolates over 3e-4 of a grid spacing.
//!
//! ## Building and memory
//! Node tables are built lazily, the first time a drive needs them (a stencil's missing
//! nodes in parallel on rayon's pool, or on the calling thread inside a rayon worker), and
//! are shared through [`crate::shared_table`]. A surface therefore holds at most
//! [`NODES`] tables and one interleaved copy of their hot quantities
//! ([`CoefficientSurface::max_bytes`]: 5.4 MB at the default 300 g-intervals), whatever
//! sequence of drives it is asked for; the process-wide cache ([`crate::shared_surface`])
//! holds at most [`crate::cache::SURFACES`] surfaces.
//!
//! ## Looking up a drive
//! [`DriveTable`] is the coefficients at one drive: the node's own table when the drive
//! is a node, otherwise the stencil's weights (computed once per drive, per lane: the
//! Lagrange weight times n/n_j or √(n/n_j)). Its g-intervals are combined when first
//! used, into a buffer the [`DriveTable`] reuses when the drive changes again; the
//! substep's fast path reads the combined interval exactly as it reads a table's. A
//! trapped atom crosses about 70 intervals in a 1 µs sample, so combining is what a drive
//! that changes every sample costs: the six quantities the substep reads are combined
//! from a copy of the nodes' tables interleaved by interval (the stencil's eight nodes
//! contiguous, 1.5 kB), |⟨a⟩|² (every sample's ideal transmission) likewise, the others
//! (U, ⟨a†a⟩) from the tables when asked for.

use crate::cache::{fill, shared_table};
use crate::fock::FockChoice;
use crate::params::{validate_drive, DriveReference, ParameterError, Parameters, MAX_DRIVE};
use crate::table::{CoefficientTable, Coefficients, Interval, LANES, NQ};
use rayon::prelude::*;
use std::sync::{Arc, Mutex, OnceLock};

/// The scale c of the grid variable u = ln(1 + n/c) \[photons\].
pub const GRID_SCALE: f64 = 0.3;
/// Grid intervals on \[0, [`MAX_DRIVE`]\] in u: the spacing in u of the former 32
/// intervals to n = 5 (0.090), kept to n = 20.
pub const GRID_INTERVALS: usize = 47;
/// Drive nodes of a surface (and so the most tables it holds).
pub const NODES: usize = GRID_INTERVALS + 1;
/// Nodes of the interpolating polynomial (its degree plus one).
pub const STENCIL: usize = 8;
/// The lowest node, in place of n = 0 \[photons\].
pub const LOWEST_NODE: f64 = 1e-4;
/// The paper's exlo, lo, hi and exhi as it states them (the controller's defaults and
/// every example system's levels) \[photons in the empty cavity\].
pub const PAPER_LEVELS: [f64; 4] = [0.05, 0.15, 0.3, 0.6];

/// Lanes that scale as √n (Re⟨a⟩, Im⟨a⟩); every other quantity scales as n.
const ODD_LANES: [usize; 2] = [4, 5];

/// The drives n = (ε/κ)² that are nodes, so that they keep their exact tables: the
/// paper's levels under both readings of what they count
/// ([`crate::params::DriveReference`]), on resonance as given and at the probe
/// frequency converted with `p`'s κ and Δcp (1.56 / 4.67 / 9.35 / 18.7 at the paper's
/// parameters). A level the converted value puts beyond [`MAX_DRIVE`] is left out.
pub fn pinned_levels(p: &Parameters) -> Vec<f64> {
    let probe = Parameters {
        drive_reference: DriveReference::Probe,
        ..*p
    };
    PAPER_LEVELS
        .iter()
        .copied()
        .chain(PAPER_LEVELS.iter().map(|&n| probe.resonant_drive(n)))
        .filter(|&n| n <= MAX_DRIVE)
        .collect()
}

/// The drive nodes of `p`'s surface: uniform in u = ln(1 + n/[`GRID_SCALE`]) from
/// [`LOWEST_NODE`] to [`MAX_DRIVE`], the nearest node moved onto each of
/// [`pinned_levels`] (two levels that would move the same node keep the first, in the
/// order of [`pinned_levels`]; at the paper's parameters they are 2 to 11 nodes apart).
/// Increasing.
pub fn drive_nodes(p: &Parameters) -> Vec<f64> {
    let du = (MAX_DRIVE / GRID_SCALE).ln_1p() / GRID_INTERVALS as f64;
    let mut nodes: Vec<f64> = (0..NODES)
        .map(|j| GRID_SCALE * (j as f64 * du).exp_m1())
        .collect();
    nodes[0] = LOWEST_NODE;
    nodes[GRID_INTERVALS] = MAX_DRIVE;
    let mut moved = [false; NODES];
    for level in pinned_levels(p) {
        let j = (((level / GRID_SCALE).ln_1p() / du).round() as usize).clamp(1, GRID_INTERVALS - 1);
        if !moved[j] {
            nodes[j] = level;
            moved[j] = true;
        }
    }
    // A pinned level next to another node cannot cross it (levels are at least half a
    // spacing from the neighbours' nominal places), but keep the order a fact.
    debug_assert!(nodes.windows(2).all(|w| w[0] < w[1]));
    nodes
}

/// The grid variable u of drive `n`.
#[inline]
fn grid_u(n: f64) -> f64 {
    (n / GRID_SCALE).ln_1p()
}

type NodeSlot = OnceLock<Result<Arc<CoefficientTable>, ParameterError>>;

/// Quantities the substep reads (⟨X⟩, D̃, β̃, ⟨σ†σ⟩, Re⟨a⟩, Im⟨a⟩: the first lanes).
const HOT: usize = 6;
/// One interval of the hot quantities: `[power * HOT + quantity]`.
type HotRow = [f64; 4 * HOT];
/// The lane of |⟨a⟩|².
const TRANSMISSION: usize = 6;

/// The hot quantities of every built node, interleaved by g-interval: `rows[k][j]` is
/// interval k of node j, so a stencil's eight nodes at one interval are 1.5 kB in a row
/// (reading them from eight separate tables made combining an interval three times
/// slower). A snapshot is immutable; adding a node makes a new one.
#[derive(Debug)]
struct Interleaved {
    /// Bit j: node j is in.
    present: u64,
    rows: Vec<[HotRow; NODES]>,
    /// |⟨a⟩|²'s four coefficients the same way (every sample's ideal transmission).
    transmission: Vec<[[f64; 4]; NODES]>,
}

impl Interleaved {
    /// This snapshot with node `j` (from `table`) added.
    fn with(&self, j: usize, table: &CoefficientTable) -> Self {
        let mut rows = if self.rows.is_empty() {
            vec![[[0.0; 4 * HOT]; NODES]; table.len()]
        } else {
            self.rows.clone()
        };
        let mut transmission = if self.transmission.is_empty() {
            vec![[[0.0; 4]; NODES]; table.len()]
        } else {
            self.transmission.clone()
        };
        for (k, (row, t)) in rows.iter_mut().zip(&mut transmission).enumerate() {
            let c = table.interval(k);
            for power in 0..4 {
                for q in 0..HOT {
                    row[j][power * HOT + q] = c[power * LANES + q];
                }
                t[j][power] = c[power * LANES + TRANSMISSION];
            }
        }
        Self {
            present: self.present | 1 << j,
            rows,
            transmission,
        }
    }
}

/// Coefficient tables at the drive nodes of one cavity parameter set and g-resolution,
/// built as drives reach them (see the module docs).
#[derive(Debug)]
pub struct CoefficientSurface {
    p: Parameters,
    intervals: usize,
    nodes: Vec<f64>,
    u: Vec<f64>,
    /// 1/n_j and 1/√n_j.
    inv_n: Vec<f64>,
    inv_sqrt_n: Vec<f64>,
    /// Per stencil start j0: 1/Π_{k≠i}(u_i − u_k) for the stencil's nodes i.
    inv_den: Vec<[f64; STENCIL]>,
    tables: Vec<NodeSlot>,
    /// The hot quantities of the built nodes (the latest snapshot).
    interleaved: Mutex<Arc<Interleaved>>,
}

impl CoefficientSurface {
    /// An empty surface (no table built yet) for `p` with `intervals` g-intervals per
    /// table. Validates both.
    pub fn new(p: &Parameters, intervals: usize) -> Result<Self, ParameterError> {
        p.validate()?;
        if !(8..=100_000).contains(&intervals) {
            return Err(ParameterError {
                name: "table_intervals",
                value: intervals as f64,
                allowed: "8..=100000".into(),
            });
        }
        let nodes = drive_nodes(p);
        let u: Vec<f64> = nodes.iter().map(|&n| grid_u(n)).collect();
        let inv_den = (0..=NODES - STENCIL)
            .map(|j0| {
                std::array::from_fn(|i| {
                    let den: f64 = (0..STENCIL)
                        .filter(|&k| k != i)
                        .map(|k| u[j0 + i] - u[j0 + k])
                        .product();
                    1.0 / den
                })
            })
            .collect();
        Ok(Self {
            p: *p,
            intervals,
            inv_n: nodes.iter().map(|n| 1.0 / n).collect(),
            inv_sqrt_n: nodes.iter().map(|n| 1.0 / n.sqrt()).collect(),
            nodes,
            u,
            inv_den,
            tables: (0..NODES).map(|_| OnceLock::new()).collect(),
            interleaved: Mutex::new(Arc::new(Interleaved {
                present: 0,
                rows: Vec::new(),
                transmission: Vec::new(),
            })),
        })
    }

    /// The drive nodes \[photons\].
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// How many node tables are built so far (at most [`NODES`]).
    pub fn built(&self) -> usize {
        self.tables.iter().filter(|t| t.get().is_some()).count()
    }

    /// Bytes held by the node tables built so far and by the interleaved copy of their
    /// hot quantities.
    pub fn bytes(&self) -> usize {
        let rows = self.intervals + 2;
        self.built() * rows * std::mem::size_of::<Interval>()
            + self.snapshot().rows.len()
                * std::mem::size_of::<([HotRow; NODES], [[f64; 4]; NODES])>()
    }

    /// The most [`Self::bytes`] can reach: every node built. At the default 300 intervals
    /// 3.2 MB of tables and 2.2 MB of their interleaved hot quantities and |⟨a⟩|². (A
    /// plant keeps the snapshot of the interleaved copy it last needed until its drive
    /// needs a node that snapshot lacks, so while tables are still being built plants can
    /// hold older, smaller snapshots.)
    pub fn max_bytes(&self) -> usize {
        let rows = self.intervals + 2;
        NODES * rows * std::mem::size_of::<Interval>()
            + rows * std::mem::size_of::<([HotRow; NODES], [[f64; 4]; NODES])>()
    }

    fn snapshot(&self) -> Arc<Interleaved> {
        Arc::clone(&self.interleaved.lock().unwrap_or_else(|e| e.into_inner()))
    }

    fn node_table(&self, j: usize) -> Result<&Arc<CoefficientTable>, ParameterError> {
        // Two racing builds (off the pool, see `fill`) both interleave node j: the same
        // values, written twice.
        fill(&self.tables[j], || {
            let table = shared_table(&self.p, self.nodes[j], self.intervals)?;
            let mut latest = self.interleaved.lock().unwrap_or_else(|e| e.into_inner());
            *latest = Arc::new(latest.with(j, &table));
            Ok(table)
        })
        .as_ref()
        .map_err(Clone::clone)
    }

    /// A node table known to be built.
    #[inline]
    fn built_table(&self, j: usize) -> &CoefficientTable {
        match self.tables[j].get() {
            Some(Ok(t)) => t,
            _ => unreachable!("a stencil's tables are built before it is used"),
        }
    }

    /// Builds the tables of nodes `range` that are missing: in parallel on rayon's pool
    /// (each table's own solves then run on its worker), or one after another on a rayon
    /// worker (see [`crate::table`]'s `nodes` on why).
    fn ensure(&self, range: std::ops::Range<usize>) -> Result<(), ParameterError> {
        let missing: Vec<usize> = range.filter(|&j| self.tables[j].get().is_none()).collect();
        if missing.len() > 1 && rayon::current_thread_index().is_none() {
            missing
                .par_iter()
                .try_for_each(|&j| self.node_table(j).map(|_| ()))?;
        }
        for j in missing {
            self.node_table(j)?;
        }
        Ok(())
    }

    /// Builds every node table (the whole drive range), e.g. before timing runs.
    pub fn build_all(&self) -> Result<(), ParameterError> {
        self.ensure(0..NODES)
    }

    /// The coefficients at `drive` (building the stencil's missing tables).
    pub fn at_drive(self: &Arc<Self>, drive: f64) -> Result<DriveTable, ParameterError> {
        validate_drive(drive)?;
        let (first, exact) = self.stencil(drive);
        Ok(match exact {
            Some(j) => DriveTable {
                drive,
                node: Some(Arc::clone(self.node_table(j)?)),
                blend: None,
            },
            None => {
                let parts = self.blend_parts(first, drive)?;
                DriveTable {
                    drive,
                    node: None,
                    blend: Some(Box::new(Blend::new(self, first, parts))),
                }
            }
        })
    }

    /// The stencil's weights and Fock choice for `drive` between nodes (its tables built).
    fn blend_parts(&self, first: usize, drive: f64) -> Result<BlendParts, ParameterError> {
        self.ensure(first..first + STENCIL)?;
        let fock = (first..first + STENCIL)
            .map(|j| self.built_table(j).fock())
            .reduce(|a, b| FockChoice {
                fock_states: a.fock_states.max(b.fock_states),
                change_to_next: a.change_to_next.max(b.change_to_next),
                automatic: a.automatic && b.automatic,
            })
            .expect("a stencil has nodes");
        Ok(BlendParts {
            factors: weights(self, first, drive),
            fock,
        })
    }

    /// The first node of the stencil for `drive`, and the node equal to it if any.
    fn stencil(&self, drive: f64) -> (usize, Option<usize>) {
        let below = self
            .nodes
            .partition_point(|&n| n <= drive)
            .saturating_sub(1);
        let exact = (self.nodes[below] == drive).then_some(below);
        let first = below.saturating_sub(STENCIL / 2 - 1).min(NODES - STENCIL);
        (first, exact)
    }
}

/// The coefficients at one drive: what a plant reads (see the module docs).
#[derive(Clone, Debug)]
pub struct DriveTable {
    drive: f64,
    /// The drive is a node: its table.
    node: Option<Arc<CoefficientTable>>,
    /// The stencil's combination, in force when `node` is `None`; kept (with its
    /// buffers) while a node is in force, for the next drive between nodes.
    blend: Option<Box<Blend>>,
}

/// The coefficients between nodes, combined per g-interval on first use.
#[derive(Clone, Debug)]
pub(crate) struct Blend {
    surface: Arc<CoefficientSurface>,
    /// The stencil's first node.
    first: usize,
    /// Per stencil node, per lane: the Lagrange weight times n/n_j (or √(n/n_j)).
    factors: [[f64; LANES]; STENCIL],
    per_g: f64,
    fock: FockChoice,
    /// A snapshot holding the stencil's nodes.
    hot: Arc<Interleaved>,
    /// Combined hot quantities per interval; `coef[k]` is valid when `stamp[k] == epoch`.
    coef: Vec<HotRow>,
    stamp: Vec<u32>,
    epoch: u32,
}

impl DriveTable {
    /// A placeholder with no coefficients (never looked up).
    pub(crate) const EMPTY: DriveTable = DriveTable {
        drive: f64::NAN,
        node: None,
        blend: None,
    };

    /// Makes this the table of `drive` on `surface`, reusing its buffers.
    pub(crate) fn retarget(
        &mut self,
        surface: &Arc<CoefficientSurface>,
        drive: f64,
    ) -> Result<(), ParameterError> {
        validate_drive(drive)?;
        let (first, exact) = surface.stencil(drive);
        if let Some(j) = exact {
            self.node = Some(Arc::clone(surface.node_table(j)?));
            self.drive = drive;
            return Ok(());
        }
        let parts = surface.blend_parts(first, drive)?;
        self.node = None;
        match &mut self.blend {
            Some(b) if Arc::ptr_eq(&b.surface, surface) => {
                let mask = ((1u64 << STENCIL) - 1) << first;
                if b.hot.present & mask != mask {
                    b.hot = surface.snapshot();
                }
                b.first = first;
                b.factors = parts.factors;
                b.fock = parts.fock;
                b.epoch = b.epoch.wrapping_add(1);
                if b.epoch == 0 {
                    b.stamp.fill(0);
                    b.epoch = 1;
                }
            }
            _ => self.blend = Some(Box::new(Blend::new(surface, first, parts))),
        }
        self.drive = drive;
        Ok(())
    }

    /// The drive \[photons in the empty cavity on resonance\].
    pub fn drive(&self) -> f64 {
        self.drive
    }

    /// Whether the drive is a node (its table used as it is).
    pub fn is_node(&self) -> bool {
        self.node.is_some()
    }

    /// The Fock truncation: the node's, or the largest of the stencil's.
    pub fn fock(&self) -> FockChoice {
        match (&self.node, &self.blend) {
            (Some(t), _) => t.fock(),
            (None, Some(b)) => b.fock,
            (None, None) => unreachable!("a drive table has a node or a blend"),
        }
    }

    /// The interval of `g` and its combined coefficients.
    /// The combination in force (a drive between nodes).
    #[inline]
    fn blend(&self) -> &Blend {
        self.blend
            .as_deref()
            .expect("a drive table without a node has a blend")
    }

    /// The interval of `g` and t in it (a drive between nodes).
    #[inline]
    fn locate(&self, g: f64) -> (&Blend, usize, f64) {
        let b = self.blend();
        let u = g.abs() * b.per_g;
        let k = (u as usize).min(b.coef.len() - 1);
        (b, k, u - k as f64)
    }

    /// Every coefficient at coupling `g` (as [`CoefficientTable::at`]).
    pub fn at(&self, g: f64) -> Coefficients {
        if let Some(t) = &self.node {
            return t.at(g);
        }
        let (b, k, t) = self.locate(g);
        Coefficients::from_values(&CoefficientTable::eval::<NQ>(&b.combine(k), t), g)
    }

    /// (⟨X⟩, D̃, β̃, ⟨σ†σ⟩, Re⟨a⟩, Im⟨a⟩) at `g` (as [`CoefficientTable::dynamics_at`]).
    #[inline]
    pub fn dynamics_at(&self, g: f64) -> [f64; 6] {
        if let Some(t) = &self.node {
            return t.dynamics_at(g);
        }
        let (b, k, t) = self.locate(g);
        let c = if b.stamp[k] == b.epoch {
            b.coef[k]
        } else {
            b.combine_hot(k)
        };
        let mut v = eval_hot(&c, t);
        if g < 0.0 {
            v[0] = -v[0];
        }
        v
    }

    /// |⟨a⟩|² at `g` \[photons\].
    pub fn transmission_at(&self, g: f64) -> f64 {
        if let Some(t) = &self.node {
            return t.transmission_at(g);
        }
        let (b, k, t) = self.locate(g);
        b.transmission(k, t)
    }

    /// U(g) \[J\].
    pub fn potential_at(&self, g: f64) -> f64 {
        if let Some(t) = &self.node {
            return t.potential_at(g);
        }
        let (b, k, t) = self.locate(g);
        b.lane(k, 8, t)
    }

    /// The source the integrator's substeps read.
    pub(crate) fn hot(&mut self) -> Hot<'_> {
        match &self.node {
            Some(t) => Hot::Node(t),
            None => Hot::Blend(
                self.blend
                    .as_deref_mut()
                    .expect("a drive table without a node has a blend"),
            ),
        }
    }
}

/// What [`DriveTable::hot`] gives the integrator.
pub(crate) enum Hot<'a> {
    Node(&'a CoefficientTable),
    Blend(&'a mut Blend),
}

/// The substep's coefficient lookup with a guessed interval (see
/// [`CoefficientTable::dynamics_near`]); `interval` may start anywhere, e.g. `usize::MAX`.
pub(crate) trait Near {
    fn dynamics_near(&mut self, g: f64, interval: &mut usize) -> [f64; 6];
}

impl Near for &CoefficientTable {
    #[inline(always)]
    fn dynamics_near(&mut self, g: f64, interval: &mut usize) -> [f64; 6] {
        CoefficientTable::dynamics_near(self, g, interval)
    }
}

impl Near for &mut Blend {
    /// As the table's, reading the combined interval; a new interval is combined (if this
    /// drive has not met it yet) in the cold path.
    #[inline(always)]
    fn dynamics_near(&mut self, g: f64, interval: &mut usize) -> [f64; 6] {
        let u = g.abs() * self.per_g;
        let k = (u as usize).min(self.coef.len() - 1);
        if k != *interval {
            *interval = self.refill(k);
        }
        let c = &self.coef[*interval];
        let mut v = eval_hot(c, u - *interval as f64);
        if g < 0.0 {
            v[0] = -v[0];
        }
        v
    }
}

/// What a [`Blend`] needs besides its buffers.
struct BlendParts {
    factors: [[f64; LANES]; STENCIL],
    fock: FockChoice,
}

impl Blend {
    fn new(surface: &Arc<CoefficientSurface>, first: usize, parts: BlendParts) -> Self {
        let table = surface.built_table(first);
        let len = table.len();
        Self {
            surface: Arc::clone(surface),
            first,
            factors: parts.factors,
            per_g: table.per_g(),
            fock: parts.fock,
            hot: surface.snapshot(),
            coef: vec![[0.0; 4 * HOT]; len],
            stamp: vec![0; len],
            epoch: 1,
        }
    }

    /// The hot quantities of interval `k`, combined from the interleaved copy: the same
    /// products summed in the same order as [`Self::combine`], so the same bits.
    #[inline]
    fn combine_hot(&self, k: usize) -> HotRow {
        let mut out = [0.0; 4 * HOT];
        let rows = &self.hot.rows[k][self.first..self.first + STENCIL];
        for (f, c) in self.factors.iter().zip(rows) {
            for power in 0..4 {
                for q in 0..HOT {
                    out[power * HOT + q] += f[q] * c[power * HOT + q];
                }
            }
        }
        out
    }

    /// |⟨a⟩|² of interval `k` at `t`, from the interleaved copy (as [`Self::lane`]).
    #[inline]
    fn transmission(&self, k: usize, t: f64) -> f64 {
        let mut c = [0.0; 4];
        let rows = &self.hot.transmission[k][self.first..self.first + STENCIL];
        for (f, row) in self.factors.iter().zip(rows) {
            for power in 0..4 {
                c[power] += f[TRANSMISSION] * row[power];
            }
        }
        let t2 = t * t;
        (c[0] + c[1] * t) + (c[2] + c[3] * t) * t2
    }

    /// Quantity `q` of interval `k` at `t`, combined from the stencil's tables.
    fn lane(&self, k: usize, q: usize, t: f64) -> f64 {
        let mut c = [0.0; 4 * LANES];
        for (i, f) in self.factors.iter().enumerate() {
            let node = self.surface.built_table(self.first + i).interval(k);
            for power in 0..4 {
                c[power * LANES + q] += f[q] * node[power * LANES + q];
            }
        }
        CoefficientTable::poly(&c, q, t)
    }

    /// Interval `k` combined from the stencil's tables.
    fn combine(&self, k: usize) -> Interval {
        let mut out = [0.0; 4 * LANES];
        for (i, f) in self.factors.iter().enumerate() {
            let c = self.surface.built_table(self.first + i).interval(k);
            for power in 0..4 {
                for q in 0..LANES {
                    out[power * LANES + q] += f[q] * c[power * LANES + q];
                }
            }
        }
        out
    }

    /// Makes interval `k` valid for this drive; returns `k` through an optimisation
    /// barrier (see [`CoefficientTable::relocate`]).
    #[cold]
    #[inline(never)]
    fn refill(&mut self, k: usize) -> usize {
        if self.stamp[k] != self.epoch {
            self.coef[k] = self.combine_hot(k);
            self.stamp[k] = self.epoch;
        }
        CoefficientTable::relocate(k)
    }
}

/// The hot quantities' cubics at `t`, evaluated as [`CoefficientTable::eval`] does.
#[inline(always)]
fn eval_hot(c: &HotRow, t: f64) -> [f64; HOT] {
    let t2 = t * t;
    let mut v = [0.0; HOT];
    for q in 0..HOT {
        let low = c[q] + c[HOT + q] * t;
        let high = c[2 * HOT + q] + c[3 * HOT + q] * t;
        v[q] = low + high * t2;
    }
    v
}

/// Per stencil node and lane: the Lagrange weight in u at `drive`, times n/n_j for the
/// lanes that scale as n and √(n/n_j) for those that scale as √n.
fn weights(s: &CoefficientSurface, first: usize, drive: f64) -> [[f64; LANES]; STENCIL] {
    let u = grid_u(drive);
    let d: [f64; STENCIL] = std::array::from_fn(|i| u - s.u[first + i]);
    let root = drive.sqrt();
    std::array::from_fn(|i| {
        let w = d
            .iter()
            .enumerate()
            .filter(|&(k, _)| k != i)
            .map(|(_, x)| x)
            .product::<f64>()
            * s.inv_den[first][i];
        let (even, odd) = (
            w * drive * s.inv_n[first + i],
            w * root * s.inv_sqrt_n[first + i],
        );
        std::array::from_fn(|q| {
            if q >= NQ {
                0.0
            } else if ODD_LANES.contains(&q) {
                odd
            } else {
                even
            }
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_holds_the_paper_levels_and_increases() {
        let p = Parameters::default();
        let nodes = drive_nodes(&p);
        assert_eq!(nodes.len(), NODES);
        let pinned = pinned_levels(&p);
        assert_eq!(
            pinned.len(),
            8,
            "both readings' four levels fit below MAX_DRIVE"
        );
        for level in pinned {
            assert!(nodes.contains(&level), "{level}");
        }
        assert!(nodes.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(nodes[NODES - 1], MAX_DRIVE);
    }

    #[test]
    fn the_substep_lookup_between_nodes_is_bit_identical_to_the_plain_one() {
        let p = Parameters::default();
        let s = Arc::new(CoefficientSurface::new(&p, 16).unwrap());
        for drive in [0.01, 0.31, 0.32] {
            let mut t = s.at_drive(drive).unwrap();
            assert!(!t.is_node());
            let mut interval = usize::MAX;
            for i in -400..=400 {
                let g = p.g0 * i as f64 / 333.0;
                let plain = t.dynamics_at(g);
                let Hot::Blend(mut b) = t.hot() else {
                    unreachable!()
                };
                let near = b.dynamics_near(g, &mut interval);
                assert_eq!(plain.map(f64::to_bits), near.map(f64::to_bits), "g = {g}");
                let all = t.at(g);
                let full = [
                    all.x_mean,
                    all.diffusion,
                    all.friction,
                    all.excited,
                    all.a.re,
                    all.a.im,
                ];
                assert_eq!(plain.map(f64::to_bits), full.map(f64::to_bits), "g = {g}");
                assert_eq!(all.abs_a_sq.to_bits(), t.transmission_at(g).to_bits());
                assert_eq!(all.potential.to_bits(), t.potential_at(g).to_bits());
            }
        }
    }

    #[test]
    fn the_weights_reproduce_polynomials_in_u() {
        let s = CoefficientSurface::new(&Parameters::default(), 16).unwrap();
        for drive in [0.0, 3e-5, 0.01, 0.2, 0.31, 1.7, 4.99] {
            let (first, _) = s.stencil(drive);
            let w = weights(&s, first, drive);
            // Σ w_i (n_i/n) = 1 for the lanes that scale as n (degree 0 in u) and
            // Σ w_i (n_i/n) u_i = u (degree 1).
            if drive > 0.0 {
                let sum: f64 = (0..STENCIL)
                    .map(|i| w[i][0] * s.nodes[first + i] / drive)
                    .sum();
                let lin: f64 = (0..STENCIL)
                    .map(|i| w[i][0] * s.nodes[first + i] / drive * s.u[first + i])
                    .sum();
                assert!((sum - 1.0).abs() < 1e-12, "{drive}: {sum}");
                assert!((lin - grid_u(drive)).abs() < 1e-12, "{drive}: {lin}");
            }
        }
    }
}
