//! Semantic validation: every value in range, the contact underdamped, the time step
//! stable, every stage and the averaging window of a sensible length, the cell small
//! enough to hold in memory. A message says what was found and what was expected,
//! and ends with the key's description from the key table.

use super::errors::{Diagnostic, ScenarioError};
use super::keys;
use super::limits::{
    MAX_FRAMES, MAX_GRID, MAX_PARTICLES, MAX_STABLE_DT_OVER_TC, MAX_STEPS, MIN_BLOCKS,
    WALL_STAGE_FACTOR,
};
use super::schema::{Count, Scenario, WindowStart};

/// A problem found by validation, before it is located in a document.
pub(super) struct Issue {
    /// Dotted path of the key the problem is reported at.
    pub(super) key: &'static str,
    /// What is wrong and what was expected.
    pub(super) message: String,
}

/// Collects issues; the helpers return whether the value passed so that dependent
/// checks can be skipped.
struct Checker {
    issues: Vec<Issue>,
}

fn num(x: f64) -> String {
    format!("{x:?}")
}

impl Checker {
    fn push(&mut self, key: &'static str, message: String) -> bool {
        self.issues.push(Issue { key, message });
        false
    }

    /// `got GOT, expected WHAT: ` and the key's description.
    fn expect(&mut self, key: &'static str, got: String, what: &str) -> bool {
        let message = format!("got {got}, expected {what}: {}", keys::doc(key));
        self.push(key, message)
    }

    fn finite(&mut self, key: &'static str, x: f64) -> bool {
        x.is_finite() || self.expect(key, num(x), "a finite number")
    }

    fn positive(&mut self, key: &'static str, x: f64) -> bool {
        self.finite(key, x) && (x > 0.0 || self.expect(key, num(x), "a number > 0"))
    }

    fn non_negative(&mut self, key: &'static str, x: f64) -> bool {
        self.finite(key, x) && (x >= 0.0 || self.expect(key, num(x), "a number >= 0"))
    }

    fn within(&mut self, key: &'static str, x: f64, lo: f64, hi: f64) -> bool {
        self.finite(key, x)
            && ((lo..=hi).contains(&x)
                || self.expect(key, num(x), &format!("a number in [{lo}, {hi}]")))
    }

    fn int_range(&mut self, key: &'static str, x: u64, lo: u64, hi: u64) -> bool {
        (lo..=hi).contains(&x)
            || self.expect(key, x.to_string(), &format!("an integer in [{lo}, {hi}]"))
    }
}

impl Scenario {
    /// Validates a scenario built in code (no source, so no line numbers).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let issues = self.check();
        if issues.is_empty() {
            return Ok(());
        }
        Err(ScenarioError::Invalid {
            file: format!("<scenario {}>", self.name),
            diagnostics: issues
                .into_iter()
                .map(|i| Diagnostic {
                    line: 0,
                    column: 0,
                    key: i.key.to_string(),
                    message: i.message,
                    snippet: None,
                })
                .collect(),
        })
    }

    /// Every problem of the scenario, in the order the checks run.
    pub(super) fn check(&self) -> Vec<Issue> {
        let mut c = Checker { issues: Vec::new() };
        self.check_name(&mut c);
        let particles_ok = self.check_particles(&mut c);
        self.check_box(&mut c, particles_ok);
        let contact_ok = self.check_contact(&mut c);
        let dt_ok = particles_ok && contact_ok && self.check_time(&mut c);
        let stages_ok = self.check_stages(&mut c, dt_ok);
        self.check_walls(&mut c, dt_ok && particles_ok);
        self.check_output(&mut c, stages_ok);
        self.check_cg(&mut c, stages_ok);
        c.issues
    }

    fn check_name(&self, c: &mut Checker) {
        let n = &self.name;
        let ok_chars = n
            .chars()
            .all(|ch| ch.is_ascii_alphanumeric() || matches!(ch, '_' | '-' | '.'));
        let first_ok = n
            .chars()
            .next()
            .is_some_and(|ch| ch.is_ascii_alphanumeric());
        if n.is_empty() || n.len() > 100 || !ok_chars || !first_ok {
            let message = format!(
                "got {:?}, expected a {}",
                truncate(n, 60),
                keys::doc("name")
            );
            c.push("name", message);
        }
    }

    fn check_particles(&self, c: &mut Checker) -> bool {
        let p = &self.particles;
        let mut ok = c.within("particles.size_ratio", p.size_ratio, 1.0, 10.0);
        ok &= c.positive("particles.diameter", p.diameter);
        ok &= c.positive("particles.density", p.density);
        if ok {
            let m = self.mean_mass();
            if !(m.is_finite() && m > 1e-300 && self.r_min() > 0.0) {
                ok = c.push(
                    "particles.diameter",
                    format!(
                        "diameter {} and density {} give a mean particle mass of {}, expected a \
                         positive finite mass",
                        num(p.diameter),
                        num(p.density),
                        num(m)
                    ),
                );
            }
        }
        for (key, count) in [
            ("particles.n_flow", p.n_flow),
            ("particles.n_wall_stage", p.n_wall_stage),
        ] {
            if let Count::Fixed(n) = count {
                if !(1..=MAX_PARTICLES).contains(&n) {
                    ok = c.expect(
                        key,
                        n.to_string(),
                        &format!(
                            "an integer in [1, {MAX_PARTICLES}] (the most particles granum can \
                             hold in memory) or \"auto\""
                        ),
                    );
                }
            }
        }
        ok
    }

    fn check_box(&self, c: &mut Checker, particles_ok: bool) {
        let g = &self.geometry;
        let d_max = if particles_ok {
            2.0 * self.r_max()
        } else {
            0.0
        };
        let mut ok = true;
        for (key, x) in [
            ("box.width", g.width),
            ("box.length", g.length),
            ("box.height", g.height),
        ] {
            let good = c.positive(key, x);
            if good && particles_ok && x < 2.0 * d_max {
                ok = c.expect(
                    key,
                    num(x),
                    &format!(
                        "at least two of the largest particle diameters (2 x {} = {})",
                        num(d_max),
                        num(2.0 * d_max)
                    ),
                );
            }
            ok &= good;
        }
        ok &= c.positive("box.wall_thickness", g.wall_thickness);
        if ok && g.wall_thickness > g.width.min(g.height) {
            ok = c.expect(
                "box.wall_thickness",
                num(g.wall_thickness),
                &format!(
                    "a wall no thicker than the box is wide or high ({})",
                    num(g.width.min(g.height))
                ),
            );
        }
        if ok {
            let v = self.flow_volume();
            let limit = MAX_PARTICLES as f64 / WALL_STAGE_FACTOR;
            if v.is_nan() || v > limit {
                c.push(
                    "box.width",
                    format!(
                        "the box W x L x H = {} x {} x {} = {:.4e} d^3 is too large: the wall stage \
                         would hold W*L*{WALL_STAGE_FACTOR}*H = {:.4e} particles; expected at most \
                         {:.4e} d^3 ({MAX_PARTICLES} particles)",
                        num(g.width),
                        num(g.length),
                        num(g.height),
                        v,
                        v * WALL_STAGE_FACTOR,
                        limit
                    ),
                );
            }
        }
    }

    fn check_contact(&self, c: &mut Checker) -> bool {
        let k = &self.contact;
        let mut ok = c.positive("contact.k_n", k.k_n);
        for (key, x) in [
            ("contact.k_s_over_k_n", k.k_s_over_k_n),
            ("contact.k_r_over_k_n", k.k_r_over_k_n),
            ("contact.k_t_over_k_n", k.k_t_over_k_n),
            ("contact.gamma_n", k.gamma_n),
            ("contact.gamma_s", k.gamma_s),
            ("contact.gamma_r", k.gamma_r),
            ("contact.gamma_t", k.gamma_t),
        ] {
            ok &= c.non_negative(key, x);
        }
        for (key, mu, ratio_key, ratio, what) in [
            (
                "contact.mu_s",
                k.mu_s,
                "k_s_over_k_n",
                k.k_s_over_k_n,
                "sliding",
            ),
            (
                "contact.mu_r",
                k.mu_r,
                "k_r_over_k_n",
                k.k_r_over_k_n,
                "rolling",
            ),
            (
                "contact.mu_t",
                k.mu_t,
                "k_t_over_k_n",
                k.k_t_over_k_n,
                "torsion",
            ),
        ] {
            let good = c.non_negative(key, mu);
            if good && mu > 0.0 && ratio == 0.0 {
                ok = c.push(
                    key,
                    format!(
                        "{what} friction without a spring: {} = {} but {ratio_key} = 0; the \
                         Coulomb limit acts on a {what} spring, expected {ratio_key} > 0 or {} = 0",
                        &key[8..],
                        num(mu),
                        &key[8..]
                    ),
                );
            }
            ok &= good;
        }
        ok
    }

    fn check_time(&self, c: &mut Checker) -> bool {
        let k = &self.contact;
        let m_eff = 0.5 * self.mean_mass();
        let critical = 2.0 * (k.k_n * m_eff).sqrt();
        if k.gamma_n >= critical || !self.collision_time().is_finite() {
            return c.push(
                "contact.gamma_n",
                format!(
                    "got {}: the contact of two mean particles is overdamped and has no collision \
                     time; expected gamma_n < 2 sqrt(k_n m_eff) = {}",
                    num(k.gamma_n),
                    num(critical)
                ),
            );
        }
        let t = &self.time;
        if !c.positive("time.dt_over_tc", t.dt_over_tc) {
            return false;
        }
        let (factor, mode_key) = self.stiffest_mode();
        let effective = t.dt_over_tc * factor;
        if effective > MAX_STABLE_DT_OVER_TC && !t.allow_unstable_dt {
            let t_c = self.collision_time();
            let stable = MAX_STABLE_DT_OVER_TC / factor;
            return match mode_key {
                None => c.push(
                    "time.dt_over_tc",
                    format!(
                        "got {} (dt = {}), beyond the stable limit: expected at most {} \
                         (dt <= {}), or time.allow_unstable_dt = true to run it anyway; \
                         time.dt_over_tc is: {}",
                        num(t.dt_over_tc),
                        num(t.dt_over_tc * t_c),
                        num(MAX_STABLE_DT_OVER_TC),
                        num(MAX_STABLE_DT_OVER_TC * t_c),
                        keys::doc("time.dt_over_tc")
                    ),
                ),
                Some(key) => c.push(
                    key,
                    format!(
                        "this stiffness makes its mode {:.3} times faster than the normal mode, so \
                         time.dt_over_tc = {} is effectively {:.3} t_c, beyond the stable limit \
                         {}; expected time.dt_over_tc <= {:.4} or a smaller ratio (the paper's \
                         ratios {}, {}, {} give all modes the normal frequency)",
                        factor,
                        num(t.dt_over_tc),
                        effective,
                        num(MAX_STABLE_DT_OVER_TC),
                        stable,
                        keys::paper("contact.k_s_over_k_n"),
                        keys::paper("contact.k_r_over_k_n"),
                        keys::paper("contact.k_t_over_k_n"),
                    ),
                ),
            };
        }
        let dt = self.time_step();
        if !(dt.is_finite() && dt > 0.0) {
            return c.push(
                "time.dt_over_tc",
                format!(
                    "gives dt = {}, expected a positive finite time step",
                    num(dt)
                ),
            );
        }
        true
    }

    fn check_stages(&self, c: &mut Checker, dt_ok: bool) -> bool {
        let s = &self.stages;
        let mut ok = c.positive("stages.wall_ke_ratio", s.wall_ke_ratio);
        ok &= c.positive("stages.fill_ke_ratio", s.fill_ke_ratio);
        for (key, n) in [
            ("stages.wall_check_every", s.wall_check_every),
            ("stages.fill_check_every", s.fill_check_every),
        ] {
            ok &= c.int_range(key, n, 1, 1_000_000_000);
        }
        for (key, x) in [
            ("stages.wall_max_time", s.wall_max_time),
            ("stages.fill_max_time", s.fill_max_time),
            ("stages.shear_time", s.shear_time),
        ] {
            let good = c.positive(key, x);
            if good && dt_ok {
                let steps = x / self.time_step();
                if steps > MAX_STEPS {
                    ok = c.push(
                        key,
                        format!(
                            "got {}, which is {:.3e} steps of dt = {}; expected at most {:.0e} \
                             steps per stage",
                            num(x),
                            steps,
                            num(self.time_step()),
                            MAX_STEPS
                        ),
                    );
                }
            }
            ok &= good;
        }
        ok && dt_ok
    }

    fn check_walls(&self, c: &mut Checker, dt_ok: bool) {
        let v = self.walls.velocity;
        if !c.finite("walls.velocity", v) {
            return;
        }
        if dt_ok {
            let step = v.abs() * self.time_step();
            let limit = 0.1 * 2.0 * self.r_min();
            if step > limit {
                c.push(
                    "walls.velocity",
                    format!(
                        "got {}: the walls would move {} d per step; expected at most a tenth of \
                         the smallest diameter ({}) per step, |v| <= {}",
                        num(v),
                        num(step),
                        num(limit),
                        num(limit / self.time_step())
                    ),
                );
            }
        }
    }

    fn check_output(&self, c: &mut Checker, stages_ok: bool) {
        let o = &self.output;
        c.positive("output.timeseries_every", o.timeseries_every);
        c.positive("output.checkpoint_every", o.checkpoint_every);
        let good = c.non_negative("output.snapshot_every", o.snapshot_every);
        if good && stages_ok && o.snapshot_every > 0.0 {
            let frames = self.stages.shear_time / o.snapshot_every;
            if frames > MAX_FRAMES {
                c.push(
                    "output.snapshot_every",
                    format!(
                        "got {}: the shear stage alone would write {:.3e} snapshot files; \
                         expected at most {:.0e} frames (or 0 for none)",
                        num(o.snapshot_every),
                        frames,
                        MAX_FRAMES
                    ),
                );
            }
        }
    }

    fn check_cg(&self, c: &mut Checker, stages_ok: bool) {
        let g = &self.cg;
        c.positive("cg.width", g.width);
        c.positive("cg.cutoff", g.cutoff);
        c.int_range("cg.nx", g.nx.into(), 1, MAX_GRID.into());
        c.int_range("cg.nz", g.nz.into(), 1, MAX_GRID.into());
        let blocks_ok = c.int_range(
            "cg.n_blocks",
            g.n_blocks.into(),
            MIN_BLOCKS.into(),
            1_000_000,
        );
        let every_ok = c.positive("cg.sample_every", g.sample_every);
        let t_max = self.stages.shear_time;
        match g.window_start {
            WindowStart::At(t0) => {
                if !c.non_negative("cg.window_start", t0) || !stages_ok {
                    return;
                }
                if t0 >= t_max {
                    c.push(
                        "cg.window_start",
                        format!(
                            "got {}: the averaging window starts outside the run, expected a \
                             time in [0, {}) (stages.shear_time = {})",
                            num(t0),
                            num(t_max),
                            num(t_max)
                        ),
                    );
                } else if blocks_ok && every_ok {
                    let samples = ((t_max - t0) / g.sample_every).floor();
                    if samples < f64::from(g.n_blocks) {
                        c.push(
                            "cg.window_start",
                            format!(
                                "the window [{}, {}] holds {} samples at cg.sample_every = {}, \
                                 expected at least cg.n_blocks = {}",
                                num(t0),
                                num(t_max),
                                samples,
                                num(g.sample_every),
                                g.n_blocks
                            ),
                        );
                    }
                }
            }
            WindowStart::Auto => {
                if stages_ok && blocks_ok && every_ok {
                    let samples = (t_max / g.sample_every).floor();
                    if samples < f64::from(g.n_blocks) {
                        c.push(
                            "cg.sample_every",
                            format!(
                                "got {}: the whole shear stage (t = {}) holds only {} samples, \
                                 expected at least cg.n_blocks = {}",
                                num(g.sample_every),
                                num(t_max),
                                samples,
                                g.n_blocks
                            ),
                        );
                    }
                }
            }
        }
    }
}

/// The first `n` characters of `s`, with an ellipsis when it was longer.
fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(n).collect();
        t.push('…');
        t
    }
}
