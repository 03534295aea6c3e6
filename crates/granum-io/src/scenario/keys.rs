//! The key table: every table and key of a scenario file, in the order the writer
//! puts them, each described once — what it means, its unit, the paper's value and
//! whether it must be written. The commented TOML of `granum preset` and
//! [`Scenario::resolved_toml`] take their comments from it, validation errors end
//! with its text ("expected a number > 0: normal stiffness k_n [m g / d] (paper
//! 2000)"), and the parser quotes it for a missing or mistyped key.

use super::schema::{Count, Scenario, WindowStart};

/// A key's value in a scenario, before it is spelt as TOML.
pub(super) enum Value {
    /// A float (written so that it reads back to the same bits).
    Float(f64),
    /// An integer.
    Int(u64),
    /// A boolean.
    Bool(bool),
    /// A string.
    Str(String),
    /// The string `"auto"`.
    Auto,
}

/// One row of the table: a table header such as `[box]`, or a key.
pub(super) struct Key {
    /// Dotted path (`box.width`); a path without a dot and without a value is a table.
    pub(super) path: &'static str,
    /// What the key means (for a table: what it holds).
    pub(super) meaning: &'static str,
    /// The unit, written in brackets; `-` for a ratio, empty for none.
    pub(super) unit: &'static str,
    /// The paper's value as text, empty when the paper has none to give (values
    /// that every preset or campaign point sets).
    pub(super) paper: &'static str,
    /// A remark written after the paper's value.
    pub(super) note: &'static str,
    /// The key has no default and must be written.
    pub(super) required: bool,
    /// The key's value in a scenario; `None` for a table.
    pub(super) value: Option<fn(&Scenario) -> Value>,
}

const fn table(path: &'static str, meaning: &'static str) -> Key {
    Key {
        path,
        meaning,
        unit: "",
        paper: "",
        note: "",
        required: false,
        value: None,
    }
}

const fn key(path: &'static str, meaning: &'static str, value: fn(&Scenario) -> Value) -> Key {
    Key {
        value: Some(value),
        ..table(path, meaning)
    }
}

impl Key {
    const fn unit(self, unit: &'static str) -> Key {
        Key { unit, ..self }
    }

    const fn paper(self, paper: &'static str) -> Key {
        Key { paper, ..self }
    }

    const fn note(self, note: &'static str) -> Key {
        Key { note, ..self }
    }

    const fn required(self) -> Key {
        Key {
            required: true,
            ..self
        }
    }

    /// Whether the row is a table header.
    pub(super) fn is_table(&self) -> bool {
        self.value.is_none()
    }

    /// The key's name inside its table (`width` for `box.width`).
    pub(super) fn name(&self) -> &'static str {
        self.path.rsplit('.').next().unwrap_or(self.path)
    }

    /// The description: `meaning [unit] (paper value; note)`, each part only when
    /// the row has it.
    pub(super) fn doc(&self) -> String {
        let mut text = self.meaning.to_string();
        if !self.unit.is_empty() {
            text.push_str(&format!(" [{}]", self.unit));
        }
        let paper = (!self.paper.is_empty()).then(|| format!("paper {}", self.paper));
        let remarks: Vec<String> = paper
            .into_iter()
            .chain((!self.note.is_empty()).then(|| self.note.to_string()))
            .collect();
        if !remarks.is_empty() {
            text.push_str(&format!(" ({})", remarks.join("; ")));
        }
        text
    }
}

fn count(c: Count) -> Value {
    match c {
        Count::Auto => Value::Auto,
        Count::Fixed(n) => Value::Int(n),
    }
}

fn window(w: WindowStart) -> Value {
    match w {
        WindowStart::Auto => Value::Auto,
        WindowStart::At(t) => Value::Float(t),
    }
}

/// Every table and key, top-level keys first, each table followed by its keys.
pub(super) static KEYS: &[Key] = &[
    key(
        "name",
        "run name: 1 to 100 characters from A-Z a-z 0-9 _ - . starting with a letter or digit",
        |s| Value::Str(s.name.clone()),
    )
    .note("the name becomes a directory name")
    .required(),
    key(
        "seed",
        "seed of every random draw (insertion positions, radii); integer >= 0",
        |s| Value::Int(s.seed),
    )
    .required(),
    table(
        "box",
        "cell geometry, in d: flow region x in [-W/2, W/2], y in [0, L) periodic, z in [0, H]",
    ),
    key("box.width", "W, width of the flow region in x", |s| {
        Value::Float(s.geometry.width)
    })
    .unit("d")
    .paper("30")
    .required(),
    key("box.length", "L, periodic length in y", |s| {
        Value::Float(s.geometry.length)
    })
    .unit("d")
    .paper("20")
    .required(),
    key(
        "box.height",
        "H, flow height: insertion height and side-wall height",
        |s| Value::Float(s.geometry.height),
    )
    .unit("d")
    .paper("30")
    .note("the bed settles to ~0.87 H")
    .required(),
    key(
        "box.wall_thickness",
        "thickness of the rough particle walls",
        |s| Value::Float(s.geometry.wall_thickness),
    )
    .unit("d")
    .paper("1"),
    table(
        "particles",
        "radii uniform in [r_min, s r_min], mean volume that of a sphere of diameter d",
    ),
    key("particles.size_ratio", "s = r_max / r_min", |s| {
        Value::Float(s.particles.size_ratio)
    })
    .unit("-")
    .paper("2^(1/3) = 1.2599"),
    key(
        "particles.diameter",
        "d, diameter of the mean-volume sphere",
        |s| Value::Float(s.particles.diameter),
    )
    .unit("d")
    .note("the length unit, 1"),
    key("particles.density", "particle density", |s| {
        Value::Float(s.particles.density)
    })
    .unit("m / d^3")
    .paper("6/pi = 1.9099")
    .note("mean particle mass 1"),
    key(
        "particles.n_flow",
        "flow particles inserted in the fill stage; \"auto\" = round(W L H)",
        |s| count(s.particles.n_flow),
    )
    .paper("18000"),
    key(
        "particles.n_wall_stage",
        "particles poured to make the rough walls; \"auto\" = round(W L 1.8 H)",
        |s| count(s.particles.n_wall_stage),
    )
    .paper("32400"),
    table(
        "contact",
        "linear spring-dashpot in normal, sliding, rolling and torsion (docs/physics.md section 1)",
    ),
    key("contact.k_n", "normal stiffness k_n", |s| {
        Value::Float(s.contact.k_n)
    })
    .unit("m g / d")
    .paper("2000"),
    key(
        "contact.k_s_over_k_n",
        "sliding stiffness ratio k_s / k_n",
        |s| Value::Float(s.contact.k_s_over_k_n),
    )
    .unit("-")
    .paper("2/7"),
    key(
        "contact.k_r_over_k_n",
        "rolling stiffness ratio k_r / k_n",
        |s| Value::Float(s.contact.k_r_over_k_n),
    )
    .unit("-")
    .paper("2/5"),
    key(
        "contact.k_t_over_k_n",
        "torsion stiffness ratio k_t / k_n",
        |s| Value::Float(s.contact.k_t_over_k_n),
    )
    .unit("-")
    .paper("2/5"),
    key("contact.gamma_n", "normal dissipation gamma_n", |s| {
        Value::Float(s.contact.gamma_n)
    })
    .unit("m sqrt(g/d)")
    .paper("2.5"),
    key("contact.gamma_s", "sliding dissipation gamma_s", |s| {
        Value::Float(s.contact.gamma_s)
    })
    .unit("m sqrt(g/d)")
    .paper("2.5"),
    key("contact.gamma_r", "rolling dissipation gamma_r", |s| {
        Value::Float(s.contact.gamma_r)
    })
    .unit("m sqrt(g/d)")
    .paper("2.5"),
    key("contact.gamma_t", "torsion dissipation gamma_t", |s| {
        Value::Float(s.contact.gamma_t)
    })
    .unit("m sqrt(g/d)")
    .paper("2.5"),
    key("contact.mu_s", "sliding friction coefficient mu_s", |s| {
        Value::Float(s.contact.mu_s)
    })
    .unit("-")
    .note("static = dynamic; 0 = no tangential force")
    .required(),
    key("contact.mu_r", "rolling friction coefficient mu_r", |s| {
        Value::Float(s.contact.mu_r)
    })
    .unit("-")
    .note("static = dynamic; 0 = no rolling resistance")
    .required(),
    key("contact.mu_t", "torsion friction coefficient mu_t", |s| {
        Value::Float(s.contact.mu_t)
    })
    .unit("-")
    .note("static = dynamic; 0 = no torsion resistance")
    .required(),
    table(
        "time",
        "time step, as a fraction of the collision time t_c of two mean particles",
    ),
    key("time.dt_over_tc", "dt / t_c", |s| {
        Value::Float(s.time.dt_over_tc)
    })
    .unit("-")
    .paper("0.1")
    .note("0.02 is the conservative textbook value"),
    key(
        "time.allow_unstable_dt",
        "accept dt_over_tc beyond 0.2",
        |s| Value::Bool(s.time.allow_unstable_dt),
    )
    .note("only to test blow-up detection"),
    table("walls", "wall motion in the shear stage"),
    key("walls.velocity", "v_y of wall particles with x > 0", |s| {
        Value::Float(s.walls.velocity)
    })
    .unit("d / sqrt(d/g)")
    .paper("0.0125")
    .note("those with x <= 0 move with -v_y")
    .required(),
    table(
        "stages",
        "the three stages: make walls, fill, shear (docs/physics.md section 3)",
    ),
    key(
        "stages.wall_ke_ratio",
        "wall stage ends when E_kin < ratio * E_el",
        |s| Value::Float(s.stages.wall_ke_ratio),
    )
    .unit("-")
    .paper("1"),
    key(
        "stages.wall_check_every",
        "steps between checks of the wall-stage criterion",
        |s| Value::Int(s.stages.wall_check_every),
    )
    .paper("101"),
    key("stages.wall_max_time", "longest wall stage", |s| {
        Value::Float(s.stages.wall_max_time)
    })
    .unit("time units")
    .note("even if the criterion is not met"),
    key(
        "stages.fill_ke_ratio",
        "fill stage ends when E_kin < ratio * E_el",
        |s| Value::Float(s.stages.fill_ke_ratio),
    )
    .unit("-")
    .paper("1"),
    key(
        "stages.fill_check_every",
        "steps between checks of the fill criterion",
        |s| Value::Int(s.stages.fill_check_every),
    )
    .paper("101"),
    key("stages.fill_max_time", "longest fill stage", |s| {
        Value::Float(s.stages.fill_max_time)
    })
    .unit("time units")
    .note("even if the criterion is not met"),
    key(
        "stages.shear_time",
        "length of the shear stage t_max",
        |s| Value::Float(s.stages.shear_time),
    )
    .unit("time units")
    .paper("4000")
    .required(),
    key(
        "stages.keep_trapped",
        "keep flow particles that enter the rough wall layer",
        |s| Value::Bool(s.stages.keep_trapped),
    )
    .note("false: taken out after the fill and at each shear check (counted in run.json)"),
    table(
        "output",
        "what the run writes, cadences in simulated time units",
    ),
    key(
        "output.timeseries_every",
        "time between rows of timeseries.csv",
        |s| Value::Float(s.output.timeseries_every),
    )
    .unit("time units"),
    key("output.checkpoint_every", "time between checkpoints", |s| {
        Value::Float(s.output.checkpoint_every)
    })
    .unit("time units")
    .note("every stage also ends with one"),
    key(
        "output.snapshot_every",
        "time between ParaView snapshots (.vtu + .pvd)",
        |s| Value::Float(s.output.snapshot_every),
    )
    .unit("time units")
    .note("0 = none"),
    key(
        "output.store_samples",
        "also store the CG samples on disk for later re-analysis (true / false)",
        |s| Value::Bool(s.output.store_samples),
    ),
    table(
        "cg",
        "coarse graining: Gaussian kernel on an nx x nz grid over [-W/2, W/2] x [0, H], \
         averaged over y",
    ),
    key(
        "cg.width",
        "w, standard deviation of the Gaussian kernel",
        |s| Value::Float(s.cg.width),
    )
    .unit("d")
    .paper("1"),
    key("cg.cutoff", "kernel cutoff in units of w", |s| {
        Value::Float(s.cg.cutoff)
    })
    .unit("-")
    .paper("3"),
    key("cg.nx", "grid points in x", |s| Value::Int(s.cg.nx.into())).paper("50"),
    key("cg.nz", "grid points in z", |s| Value::Int(s.cg.nz.into())).paper("50"),
    key(
        "cg.sample_every",
        "time between samples fed to the time average",
        |s| Value::Float(s.cg.sample_every),
    )
    .unit("time units")
    .paper("10, i.e. 2011 steps"),
    key(
        "cg.window_start",
        "shear-stage time where averaging starts",
        |s| window(s.cg.window_start),
    )
    .unit("time units")
    .paper("1000")
    .note("or \"auto\": the steady-state detection decides"),
    key(
        "cg.n_blocks",
        "blocks for block-average standard errors and the steady-state check",
        |s| Value::Int(s.cg.n_blocks.into()),
    )
    .note("at least 8"),
];

/// The row of `path`, if there is one.
pub(super) fn find(path: &str) -> Option<&'static Key> {
    KEYS.iter().find(|k| k.path == path)
}

/// The description of `path` ([`Key::doc`]), empty for a path not in the table.
pub(super) fn doc(path: &str) -> String {
    find(path).map_or_else(String::new, Key::doc)
}

/// The paper's value of `path` as text, empty when there is none.
pub(super) fn paper(path: &str) -> &'static str {
    find(path).map_or("", |k| k.paper)
}

/// The key paths [`Scenario::resolved_toml`] writes (every field), in order.
pub fn scenario_keys() -> Vec<&'static str> {
    KEYS.iter()
        .filter(|k| !k.is_table())
        .map(|k| k.path)
        .collect()
}
