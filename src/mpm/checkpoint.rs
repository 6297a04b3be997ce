//! Checkpoint files of a run (`seaice run --checkpoint-every N`, `seaice run --resume DIR`).
//!
//! A checkpoint holds everything a resumed run needs to continue to a result bitwise identical to
//! an uninterrupted one: the scene (its text, file name and `--set` overrides, so the resumed run
//! validates exactly the same scene), every particle array in its current order, the simulated time,
//! the step counters, dt statistics and phase timings, the solver state (CFL speed of the last step, mass guard,
//! sort order and bands), and the run loop's own state (next snapshot, snapshots written, the
//! rows of `leads.csv` so far).
//!
//! Format: raw little-endian bytes (f64 as their IEEE bits, so every value round-trips exactly,
//! NaN and infinity included): the magic `SEAICE-CKPT`, a format version (u32), then the fields in
//! a fixed order; strings and arrays are prefixed by their length (u64); last, the FNV-1a 64-bit
//! checksum ([`fnv1a64`]) of all the bytes before it (u64), checked before any field is read so
//! a damaged file is reported as corrupted rather than resumed with garbage. The file is written
//! atomically ([`crate::output::write_atomic`]): a reader sees the previous checkpoint or the new
//! one, never a half-written file.

use super::leads::LeadStats;
use super::particles::Particles;
use super::solver::{Counters, Mpm, SolverState};
use crate::material::{Crack, MAX_CRACKS};
use crate::output::write_atomic;
use crate::tensor::Sym2;
use std::path::Path;

/// File name of the checkpoint in a run's output directory.
pub const FILE_NAME: &str = "checkpoint.bin";

/// The checkpoint file of rank `rank` of a decomposed run (`mpm::dist`): its own points and
/// state, in [`Checkpoint`]'s format.
pub fn rank_file_name(rank: usize) -> String {
    format!("checkpoint.rank{rank}.bin")
}

/// The slabs of a decomposed run's checkpoint (written by rank 0 with the rank files): the
/// number of ranks and each rank's first band, as text.
pub const RANKS_FILE: &str = "checkpoint.ranks";

/// The text of [`RANKS_FILE`] for slab edges `ranges` (first band of each rank, then the band
/// count) at step `step`.
pub fn ranks_text(ranges: &[usize], step: u64) -> String {
    let r: Vec<String> = ranges.iter().map(|b| b.to_string()).collect();
    format!(
        "seaice slabs\nranks {}\nstep {step}\nranges {}\n",
        ranges.len() - 1,
        r.join(" ")
    )
}

/// Parses [`ranks_text`]: `(ranks, step, ranges)`; `file` names it in errors.
pub fn parse_ranks(text: &str, file: &str) -> Result<(usize, u64, Vec<usize>), String> {
    let bad = |m: &str| {
        format!(
            "{file}: {m} (a seaice slabs file has lines `seaice slabs`, `ranks N`, `step S`, `ranges B0 B1 ...`)"
        )
    };
    let mut l = text.lines();
    if l.next() != Some("seaice slabs") {
        return Err(bad("not a seaice slabs file"));
    }
    let mut field = |k: &str| -> Result<String, String> {
        l.next()
            .and_then(|s| s.strip_prefix(k))
            .map(|s| s.trim().to_string())
            .ok_or_else(|| bad(&format!("no `{k}` line")))
    };
    let ranks = field("ranks ")?
        .parse()
        .map_err(|_| bad("bad rank count"))?;
    let step = field("step ")?.parse().map_err(|_| bad("bad step"))?;
    let ranges: Result<Vec<usize>, _> = field("ranges ")?.split(' ').map(str::parse).collect();
    let ranges = ranges.map_err(|_| bad("bad ranges"))?;
    if ranges.len() != ranks + 1 || ranges.windows(2).any(|w| w[0] >= w[1]) || ranges[0] != 0 {
        return Err(bad("ranges are not one increasing first band per rank"));
    }
    Ok((ranks, step, ranges))
}
const MAGIC: &[u8; 11] = b"SEAICE-CKPT";
/// Format version: 4 appended the checksum; 5 the points' half-widths (GIMP).
const VERSION: u32 = 5;
/// Bytes of the trailing checksum.
const CHECKSUM_LEN: usize = 8;

/// FNV-1a 64-bit hash of `bytes` (the checkpoint's integrity check: any change of one byte, and
/// almost any other damage, changes it).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes
        .iter()
        .fold(OFFSET, |h, &b| (h ^ u64::from(b)).wrapping_mul(PRIME))
}

/// Where the scene of a run came from (stored in its checkpoints).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SceneSource {
    /// The name used in messages and to anchor relative material paths.
    pub file: String,
    /// The scene's TOML text.
    pub text: String,
    /// `--set KEY=VALUE` overrides, in order.
    pub overrides: Vec<String>,
}

/// State of the run loop (beyond the model).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct LoopState {
    /// Index of the next snapshot time.
    pub next_snapshot: usize,
    /// Tags of the snapshots written so far.
    pub snapshots: Vec<String>,
    /// Rows of `leads.csv` so far.
    pub lead_rows: Vec<LeadStats>,
    /// Smallest CFL step so far (s).
    pub dt_cfl_min: f64,
}

/// A checkpoint: scene, model state and loop state.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    pub scene: SceneSource,
    pub particles: Particles,
    pub solver: SolverState,
    pub run: LoopState,
}

/// A checkpoint file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("cannot read checkpoint {file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("checkpoint {file}: {message}")]
    Format { file: String, message: String },
    /// The stored checksum does not match the file's bytes (damaged on disk or in transfer).
    #[error(
        "checkpoint {file} is corrupted: checksum mismatch (stored {stored:016x}, computed \
         {computed:016x}); start the run again without --resume"
    )]
    Corrupted {
        file: String,
        stored: u64,
        computed: u64,
    },
}

struct W(Vec<u8>);
impl W {
    fn u8(&mut self, v: u8) {
        self.0.push(v)
    }
    fn u16(&mut self, v: u16) {
        self.0.extend_from_slice(&v.to_le_bytes())
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes())
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes())
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits())
    }
    fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for &x in v {
            self.f64(x)
        }
    }
}

struct R<'a> {
    b: &'a [u8],
    at: usize,
}
type Res<T> = Result<T, String>;
impl R<'_> {
    fn take(&mut self, n: usize) -> Res<&[u8]> {
        if self.b.len() - self.at < n {
            return Err(format!("truncated at byte {} (needs {n} more)", self.at));
        }
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u8(&mut self) -> Res<u8> {
        Ok(self.take(1)?[0])
    }
    fn u16(&mut self) -> Res<u16> {
        Ok(u16::from_le_bytes(
            self.take(2)?.try_into().unwrap_or([0; 2]),
        ))
    }
    fn u32(&mut self) -> Res<u32> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().unwrap_or([0; 4]),
        ))
    }
    fn u64(&mut self) -> Res<u64> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().unwrap_or([0; 8]),
        ))
    }
    fn f64(&mut self) -> Res<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    /// A length that fits in the rest of the file at `each` bytes per element.
    fn len(&mut self, each: usize) -> Res<usize> {
        let n = self.u64()?;
        let rest = (self.b.len() - self.at) as u64;
        if n.saturating_mul(each.max(1) as u64) > rest {
            return Err(format!("length {n} at byte {} exceeds the file", self.at));
        }
        Ok(n as usize)
    }
    fn str(&mut self) -> Res<String> {
        let n = self.len(1)?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| "a string is not UTF-8".into())
    }
    fn f64s(&mut self) -> Res<Vec<f64>> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
}

impl Checkpoint {
    /// The checkpoint of `mpm` in its run.
    pub fn of(mpm: &Mpm, scene: &SceneSource, run: &LoopState) -> Checkpoint {
        let mut particles = Particles::default();
        particles.copy_from(&mpm.particles);
        Checkpoint {
            scene: scene.clone(),
            particles,
            solver: mpm.solver_state(),
            run: run.clone(),
        }
    }

    /// Serialises to bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let p = &self.particles;
        let mut w = W(Vec::with_capacity(
            256 + p.len() * (14 * 8 + MAX_CRACKS * 40),
        ));
        w.0.extend_from_slice(MAGIC);
        w.u32(VERSION);
        w.str(&self.scene.file);
        w.str(&self.scene.text);
        w.u64(self.scene.overrides.len() as u64);
        for o in &self.scene.overrides {
            w.str(o);
        }
        let s = &self.solver;
        w.f64(s.time);
        let c = &s.counters;
        w.u64(c.steps);
        w.u64(c.particle_steps);
        w.f64(c.dt_min);
        w.f64(c.dt_max);
        w.f64(c.dt_sum);
        w.u64(c.removed as u64);
        w.u64(c.sorts);
        for v in [c.sort_seconds, c.p2g_seconds, c.grid_seconds, c.g2p_seconds] {
            w.f64(v);
        }
        w.f64(s.vmax);
        w.f64(s.mtol);
        w.u8(s.needs_sort as u8);
        w.u64(s.band_rows as u64);
        w.u64(s.bands.len() as u64);
        for &b in &s.bands {
            w.u64(b as u64);
        }
        // particles
        for a in [
            &p.x, &p.y, &p.vx, &p.vy, &p.mass, &p.area, &p.thick, &p.conc, &p.len,
        ] {
            w.f64s(a);
        }
        w.f64s(&p.half_width_x);
        w.f64s(&p.half_width_y);
        w.u64(p.len() as u64);
        for k in 0..p.len() {
            let st = p.stress[k];
            w.f64(st.xx);
            w.f64(st.yy);
            w.f64(st.xy);
            w.u8(p.n_cracks[k]);
            for c in &p.cracks[k] {
                w.f64(c.angle);
                w.f64(c.un);
                w.f64(c.ut);
                w.u8(c.broken as u8);
                w.f64(c.dissipation);
                w.f64(c.uc);
            }
            w.u16(p.mat[k]);
            w.u32(p.id[k]);
        }
        // loop
        let r = &self.run;
        w.f64(r.dt_cfl_min);
        w.u64(r.next_snapshot as u64);
        w.u64(r.snapshots.len() as u64);
        for t in &r.snapshots {
            w.str(t);
        }
        w.u64(r.lead_rows.len() as u64);
        for l in &r.lead_rows {
            w.f64(l.time);
            w.u64(l.failed_points as u64);
            w.u64(l.cracks as u64);
            w.f64(l.max_un);
            w.f64(l.max_un_at.0);
            w.f64(l.max_un_at.1);
            w.f64(l.max_abs_ut);
            w.f64(l.max_abs_ut_at.0);
            w.f64(l.max_abs_ut_at.1);
            w.f64(l.open_water_area);
            w.f64(l.ice_area);
        }
        w.0.extend_from_slice(b"END");
        let sum = fnv1a64(&w.0);
        w.u64(sum);
        w.0
    }

    /// Parses bytes written by [`Checkpoint::to_bytes`]; `file` names the source in errors.
    pub fn from_bytes(b: &[u8], file: &str) -> Result<Checkpoint, CheckpointError> {
        let fmt = |message: String| CheckpointError::Format {
            file: file.to_string(),
            message,
        };
        if b.len() < MAGIC.len() + 4 || &b[..MAGIC.len()] != MAGIC {
            return Err(fmt("not a seaice checkpoint (bad magic)".into()));
        }
        let mut r = R { b, at: MAGIC.len() };
        let v = r.u32().map_err(fmt)?;
        if v != VERSION {
            return Err(fmt(format!(
                "format version {v}, this build reads {VERSION}"
            )));
        }
        if b.len() < r.at + CHECKSUM_LEN {
            return Err(fmt(format!("truncated at byte {} (no checksum)", b.len())));
        }
        let (body, tail) = b.split_at(b.len() - CHECKSUM_LEN);
        let stored = u64::from_le_bytes(tail.try_into().unwrap_or([0; 8]));
        let computed = fnv1a64(body);
        if stored != computed {
            return Err(CheckpointError::Corrupted {
                file: file.to_string(),
                stored,
                computed,
            });
        }
        let mut r = R { b: body, at: r.at };
        Self::parse(&mut r).map_err(fmt)
    }

    fn parse(r: &mut R) -> Res<Checkpoint> {
        let file = r.str()?;
        let text = r.str()?;
        let no = r.len(8)?;
        let overrides = (0..no).map(|_| r.str()).collect::<Res<Vec<_>>>()?;
        let time = r.f64()?;
        let counters = Counters {
            steps: r.u64()?,
            particle_steps: r.u64()?,
            dt_min: r.f64()?,
            dt_max: r.f64()?,
            dt_sum: r.f64()?,
            removed: r.u64()? as usize,
            sorts: r.u64()?,
            sort_seconds: r.f64()?,
            p2g_seconds: r.f64()?,
            grid_seconds: r.f64()?,
            g2p_seconds: r.f64()?,
        };
        let vmax = r.f64()?;
        let mtol = r.f64()?;
        let needs_sort = r.u8()? != 0;
        let band_rows = r.u64()? as usize;
        let nb = r.len(8)?;
        let bands = (0..nb)
            .map(|_| r.u64().map(|v| v as usize))
            .collect::<Res<Vec<_>>>()?;
        // (fields read in the file's order: struct fields evaluate as written)
        let mut p = Particles {
            x: r.f64s()?,
            y: r.f64s()?,
            vx: r.f64s()?,
            vy: r.f64s()?,
            mass: r.f64s()?,
            area: r.f64s()?,
            thick: r.f64s()?,
            conc: r.f64s()?,
            len: r.f64s()?,
            ..Default::default()
        };
        let (hx, hy) = (r.f64s()?, r.f64s()?);
        if hx.len() != p.x.len() || hy.len() != p.x.len() {
            return Err("particle arrays of different lengths".into());
        }
        (p.half_width_x, p.half_width_y) = (hx, hy);
        let n = r.len(31 + MAX_CRACKS * 33)?;
        for a in [
            &p.y, &p.vx, &p.vy, &p.mass, &p.area, &p.thick, &p.conc, &p.len,
        ] {
            if a.len() != p.x.len() {
                return Err("particle arrays of different lengths".into());
            }
        }
        if n != p.x.len() {
            return Err(format!("{n} point states for {} points", p.x.len()));
        }
        for _ in 0..n {
            p.stress.push(Sym2 {
                xx: r.f64()?,
                yy: r.f64()?,
                xy: r.f64()?,
            });
            let nc = r.u8()?;
            if nc as usize > MAX_CRACKS {
                return Err(format!("a point with {nc} cracks (at most {MAX_CRACKS})"));
            }
            p.n_cracks.push(nc);
            let mut cr = [Crack::default(); MAX_CRACKS];
            for c in cr.iter_mut() {
                c.angle = r.f64()?;
                c.un = r.f64()?;
                c.ut = r.f64()?;
                c.broken = r.u8()? != 0;
                c.dissipation = r.f64()?;
                c.uc = r.f64()?;
            }
            p.cracks.push(cr);
            p.mat.push(r.u16()?);
            p.id.push(r.u32()?);
        }
        let dt_cfl_min = r.f64()?;
        let next_snapshot = r.u64()? as usize;
        let ns = r.len(8)?;
        let snapshots = (0..ns).map(|_| r.str()).collect::<Res<Vec<_>>>()?;
        let nl = r.len(88)?;
        let mut lead_rows = Vec::with_capacity(nl);
        for _ in 0..nl {
            lead_rows.push(LeadStats {
                time: r.f64()?,
                failed_points: r.u64()? as usize,
                cracks: r.u64()? as usize,
                max_un: r.f64()?,
                max_un_at: (r.f64()?, r.f64()?),
                max_abs_ut: r.f64()?,
                max_abs_ut_at: (r.f64()?, r.f64()?),
                open_water_area: r.f64()?,
                ice_area: r.f64()?,
            });
        }
        if r.take(3)? != b"END" || r.at != r.b.len() {
            return Err("trailing or missing end marker".into());
        }
        Ok(Checkpoint {
            scene: SceneSource {
                file,
                text,
                overrides,
            },
            particles: p,
            solver: SolverState {
                time,
                counters,
                vmax,
                mtol,
                needs_sort,
                band_rows,
                bands,
            },
            run: LoopState {
                next_snapshot,
                snapshots,
                lead_rows,
                dt_cfl_min,
            },
        })
    }

    /// Writes the checkpoint atomically to `path`.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, &self.to_bytes())
    }

    /// Reads a checkpoint file.
    pub fn read(path: &Path) -> Result<Checkpoint, CheckpointError> {
        let file = path.display().to_string();
        let b = std::fs::read(path).map_err(|source| CheckpointError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_bytes(&b, &file)
    }

    /// Puts the checkpoint's points and solver state into `mpm` (built from the same scene).
    pub fn restore_into(&self, mpm: &mut Mpm) -> Result<(), super::solver::MpmError> {
        let mut p = Particles::default();
        p.copy_from(&self.particles);
        mpm.restore(p, self.solver.clone())
    }
}
