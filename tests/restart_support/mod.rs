//! Helpers of the restart tests: a small case (pack and rate insertion, a moving wall, rolling
//! springs: every section of a restart file holds something), case folders, the frame of a
//! restart file.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The case's JSON; `end` its end time [s], `restart` the `restart` section's inside.
pub fn case_json(end: f64, restart: &str) -> String {
    format!(
        r#"{{
  "domain": {{ "min": [-0.001, -0.001, -0.001], "max": [0.017, 0.017, 0.04] }},
  "materials": {{
    "p": {{ "youngs_modulus": 1e7, "poisson_ratio": 0.3, "restitution": 0.5, "friction": 0.5, "density": 2500, "rolling_friction": 0.1 }},
    "w": {{ "youngs_modulus": 1e7, "poisson_ratio": 0.3, "restitution": 0.5, "friction": 0.5 }}
  }},
  "templates": {{ "t": {{ "material": "p", "radius": 0.0005 }} }},
  "walls": [
    {{ "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "w" }},
    {{ "type": "plane", "point": [0, 0, 0], "normal": [1, 0, 0], "material": "w", "velocity": [0.01, 0, 0] }},
    {{ "type": "plane", "point": [0.016, 0, 0], "normal": [-1, 0, 0], "material": "w" }},
    {{ "type": "plane", "point": [0, 0, 0], "normal": [0, 1, 0], "material": "w" }},
    {{ "type": "plane", "point": [0, 0.016, 0], "normal": [0, -1, 0], "material": "w" }}
  ],
  "contact": {{ "model": "hertzMindlin" }},
  "rolling": {{ "model": "epsd", "damping_ratio": 0.3 }},
  "insertion": [
    {{ "type": "pack", "template": "t", "count": 300, "region": {{ "type": "box", "min": [0, 0, 0], "max": [0.016, 0.016, 0.02] }} }},
    {{ "type": "rate", "template": "t", "particles_per_second": 10000, "start": 0.0, "end": 0.02, "region": {{ "type": "box", "min": [0, 0, 0.03], "max": [0.016, 0.016, 0.04] }} }}
  ],
  "dt": 2e-6,
  "end_time": {end},
  "threads": 1,
  "restart": {{ {restart} }}
}}"#
    )
}

/// A fresh case folder `<tmp>/foamdem-<name>-<pid>` holding `DEM/dem.json` = `json`.
pub fn case_dir(name: &str, json: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("foamdem-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("DEM")).unwrap();
    std::fs::write(dir.join("DEM/dem.json"), json).unwrap();
    dir
}

/// The sections of a restart file: (name, start of its frame, end of its frame).
pub fn sections(b: &[u8]) -> Vec<(String, usize, usize)> {
    let le = |at: usize| u64::from_le_bytes(b[at..at + 8].try_into().unwrap()) as usize;
    let mut out = Vec::new();
    let mut at = 32;
    for _ in 0..le(24) {
        let name = String::from_utf8_lossy(&b[at..at + 16])
            .trim_end_matches('\0')
            .to_string();
        let end = at + 16 + 8 + le(at + 16) + 4;
        out.push((name, at, end));
        at = end;
    }
    out
}

/// `foamdem` (the build under test).
pub fn foamdem() -> &'static str {
    env!("CARGO_BIN_EXE_foamdem")
}

/// The restart files of a case folder, sorted.
pub fn restart_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("restart"))
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    v.sort();
    v
}
