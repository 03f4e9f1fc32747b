//! Compact byte (de)serialisation of a whole [`Controller`] (parameters, tables and state),
//! for fmi2SerializeFMUstate. Little-endian, f64 as raw bits, so a restored controller is
//! bit-identical and continues exactly as the original would have.
//!
//! Layout: magic `FBCTRL`, version byte, the parameters, the four optional tables, the
//! dynamic state. Reading checks the magic and version, every length against the bytes
//! left (a truncated buffer is [`Error::Truncated`], never a panic or a huge allocation),
//! re-validates parameters and tables, checks state consistency, and rejects trailing
//! bytes ([`Error::Corrupt`]).

use crate::boxcar::BoxFilter;
use crate::controller::Controller;
use crate::dd::Dd;
use crate::error::Error;
use crate::lookup::{LevelTables, TransmissionMap};
use crate::params::{Level, Params, Strategy};
use crate::slope::LsqSlope;
use crate::strategy::{Pending, Switcher};

const MAGIC: &[u8; 6] = b"FBCTRL";
/// 2: the trigger filter (`trigger_cutoff` and its state).
const VERSION: u8 = 2;

struct Writer<'a>(&'a mut Vec<u8>);

impl Writer<'_> {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn dd(&mut self, v: Dd) {
        self.f64(v.hi);
        self.f64(v.lo);
    }
    fn opt_u64(&mut self, v: Option<u64>) {
        self.u8(v.is_some() as u8);
        self.u64(v.unwrap_or(0));
    }
    fn opt_pending(&mut self, v: Option<Pending>) {
        self.u8(v.is_some() as u8);
        let p = v.unwrap_or(Pending { due: 0, seq: 0 });
        self.u64(p.due);
        self.u64(p.seq);
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.f64(x));
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

fn corrupt(reason: impl Into<String>) -> Error {
    Error::Corrupt {
        reason: reason.into(),
    }
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], Error> {
        let available = self.bytes.len() - self.at;
        if n > available {
            return Err(Error::Truncated {
                needed: n,
                available,
            });
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, Error> {
        Ok(self.take(1)?[0])
    }
    fn flag(&mut self) -> Result<bool, Error> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(corrupt(format!("flag byte {b} at offset {}", self.at - 1))),
        }
    }
    fn u64(&mut self) -> Result<u64, Error> {
        let b = self.take(8)?;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    fn usize(&mut self) -> Result<usize, Error> {
        usize::try_from(self.u64()?).map_err(|_| corrupt("length does not fit in usize"))
    }
    fn f64(&mut self) -> Result<f64, Error> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn dd(&mut self) -> Result<Dd, Error> {
        Ok(Dd {
            hi: self.f64()?,
            lo: self.f64()?,
        })
    }
    fn opt_u64(&mut self) -> Result<Option<u64>, Error> {
        let some = self.flag()?;
        let v = self.u64()?;
        Ok(some.then_some(v))
    }
    fn opt_pending(&mut self) -> Result<Option<Pending>, Error> {
        let some = self.flag()?;
        let due = self.u64()?;
        let seq = self.u64()?;
        Ok(some.then_some(Pending { due, seq }))
    }
    fn f64s(&mut self) -> Result<Vec<f64>, Error> {
        let n = self.usize()?;
        // Check the length against the bytes left before allocating.
        let bytes = self.take(n.checked_mul(8).ok_or_else(|| corrupt("length overflow"))?)?;
        Ok(bytes
            .chunks_exact(8)
            .map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().expect("8 bytes"))))
            .collect())
    }
    fn level(&mut self) -> Result<Level, Error> {
        let i = self.u8()?;
        Level::from_index(i as usize).ok_or_else(|| corrupt(format!("level index {i}")))
    }
}

impl Controller {
    /// Appends the whole controller (parameters, tables, state) to `out`.
    pub fn save(&self, out: &mut Vec<u8>) {
        let mut w = Writer(out);
        w.0.extend_from_slice(MAGIC);
        w.u8(VERSION);
        let p = &self.params;
        for v in [
            p.dt,
            p.lowpass_cutoff,
            p.slope_window,
            p.trigger_threshold,
            p.trigger_cutoff,
            p.n_exlo,
            p.n_lo,
            p.n_hi,
            p.n_exhi,
            p.open_loop_period,
            p.lim,
            p.delta,
            p.box_filter,
            p.initial_switch_delay,
            p.wait_offset,
        ] {
            w.f64(v);
        }
        w.u8(p.strategy.index() as u8);
        for l in [p.constant_level, p.level_high, p.level_low] {
            w.u8(l.index() as u8);
        }
        for level in Level::ALL {
            match self.tables.get(level) {
                None => w.u8(0),
                Some(map) => {
                    w.u8(1);
                    let (rho, t): (Vec<f64>, Vec<f64>) = map.samples().unzip();
                    w.f64s(&rho);
                    w.f64s(&t);
                }
            }
        }
        w.f64(self.lowpass.output());
        w.f64(self.trigger_lowpass.output());
        let (buf, head, len, s0, s1) = self.slope.raw();
        w.f64s(buf);
        w.u64(head as u64);
        w.u64(len as u64);
        w.dd(s0);
        w.dd(s1);
        let (buf, head, len, sum) = self.boxcar.raw();
        w.f64s(buf);
        w.u64(head as u64);
        w.u64(len as u64);
        w.dd(sum);
        let s = &self.switcher;
        w.u8(s.hysteresis.prev.is_some() as u8);
        w.f64(s.hysteresis.prev.unwrap_or(0.0));
        w.opt_u64(s.last_up);
        w.opt_u64(s.last_down);
        w.opt_u64(s.cycle);
        w.opt_pending(s.pending_high);
        w.opt_pending(s.pending_low);
        w.u64(s.seq);
        w.u64(self.k);
        w.u8(self.level.index() as u8);
        w.opt_u64(self.trigger.map(|t| t.0));
        w.f64(self.trigger.map_or(0.0, |t| t.1));
        w.u64(self.switch_count);
        w.u64(self.clamp_count);
    }

    /// Rebuilds a controller from bytes written by [`Controller::save`].
    pub fn load(bytes: &[u8]) -> Result<Controller, Error> {
        let mut r = Reader { bytes, at: 0 };
        if r.take(MAGIC.len())? != MAGIC {
            return Err(corrupt("bad magic: not a feedback controller state"));
        }
        let version = r.u8()?;
        if version != VERSION {
            return Err(corrupt(format!("version {version}, expected {VERSION}")));
        }
        let mut f = [0.0; 15];
        for v in f.iter_mut() {
            *v = r.f64()?;
        }
        let strategy_index = r.u8()?;
        let strategy = Strategy::from_index(strategy_index as usize)
            .ok_or_else(|| corrupt(format!("strategy index {strategy_index}")))?;
        let params = Params {
            dt: f[0],
            lowpass_cutoff: f[1],
            slope_window: f[2],
            trigger_threshold: f[3],
            trigger_cutoff: f[4],
            n_exlo: f[5],
            n_lo: f[6],
            n_hi: f[7],
            n_exhi: f[8],
            open_loop_period: f[9],
            lim: f[10],
            delta: f[11],
            box_filter: f[12],
            initial_switch_delay: f[13],
            wait_offset: f[14],
            strategy,
            constant_level: r.level()?,
            level_high: r.level()?,
            level_low: r.level()?,
        };
        let mut tables = LevelTables::new();
        for level in Level::ALL {
            if r.flag()? {
                let rho = r.f64s()?;
                let t = r.f64s()?;
                if rho.len() != t.len() {
                    return Err(corrupt(format!(
                        "table {level}: {} rho, {} T",
                        rho.len(),
                        t.len()
                    )));
                }
                let samples: Vec<(f64, f64)> = rho.into_iter().zip(t).collect();
                tables.insert(level, TransmissionMap::from_samples(&samples)?);
            }
        }
        // Validates the parameters and the tables, and derives α, limits, sizes.
        let mut c = Controller::new(params, tables)?;
        // The filter states (Controller::new built both filters at their cutoffs): finite,
        // as stepping only ever feeds them finite inputs.
        for (filter, name) in [
            (&mut c.lowpass, "low-pass"),
            (&mut c.trigger_lowpass, "trigger low-pass"),
        ] {
            let y = r.f64()?;
            if !y.is_finite() {
                return Err(corrupt(format!("{name} state {y} is not finite")));
            }
            filter.set_output(y);
        }
        let buf = r.f64s()?;
        let (head, len) = (r.usize()?, r.usize()?);
        let (s0, s1) = (r.dd()?, r.dd()?);
        c.slope = LsqSlope::from_raw(c.slope.window(), params.dt, buf, head, len, s0, s1)
            .ok_or_else(|| corrupt("inconsistent slope window"))?;
        let buf = r.f64s()?;
        if buf.len() != c.samples.box_filter as usize {
            return Err(corrupt("box filter length does not match box_filter"));
        }
        let (head, len) = (r.usize()?, r.usize()?);
        let sum = r.dd()?;
        c.boxcar = BoxFilter::from_raw(buf, head, len, sum)
            .ok_or_else(|| corrupt("inconsistent box filter"))?;
        let mut s = Switcher::new(&params);
        let has_prev = r.flag()?;
        let prev = r.f64()?;
        s.hysteresis.prev = has_prev.then_some(prev);
        s.last_up = r.opt_u64()?;
        s.last_down = r.opt_u64()?;
        s.cycle = r.opt_u64()?;
        s.pending_high = r.opt_pending()?;
        s.pending_low = r.opt_pending()?;
        s.seq = r.u64()?;
        c.switcher = s;
        c.k = r.u64()?;
        c.level = r.level()?;
        let trigger_index = r.opt_u64()?;
        let trigger_time = r.f64()?;
        c.trigger = trigger_index.map(|k0| (k0, trigger_time));
        c.switch_count = r.u64()?;
        c.clamp_count = r.u64()?;
        if c.tables.get(c.level).is_none() {
            return Err(corrupt(format!("level {} in force has no table", c.level)));
        }
        if r.at != bytes.len() {
            return Err(corrupt(format!(
                "{} trailing bytes after the state",
                bytes.len() - r.at
            )));
        }
        Ok(c)
    }
}
