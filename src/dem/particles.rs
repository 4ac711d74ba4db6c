//! Spheres as flat per-particle arrays (cache friendly, easy to split across threads), plus a
//! registry of named per-particle properties that models request when they are configured
//! (lazy storage: a scene that uses no such model allocates nothing for it).

use nalgebra::Vector3;

pub type V3 = Vector3<f64>;

pub use crate::dem::state::{gather, ColumnMut, ColumnRef, Prop, Registry};

/// A core column of `Particles`: its name (in restart and VTK files), whether VTK writes it,
/// and its values.
#[derive(Debug)]
pub struct CoreColumn<C> {
    pub name: &'static str,
    pub output: bool,
    pub col: C,
}

/// The core columns, declared once: `$cb!(self_expr; field: Kind "name" output, ...)`. The
/// order is the VTK and restart order (VTK: those marked true, after the positions).
macro_rules! core_columns {
    ($cb:ident, $s:expr) => {
        $cb!($s;
            id: U64 "id" true,
            radius: F64 "radius" true,
            v: V3 "velocity" true,
            w: V3 "angular_velocity" true,
            f: V3 "force" true,
            x: V3 "position" false,
            t: V3 "torque" false,
            mass: F64 "mass" false,
            inv_mass: F64 "inv_mass" false,
            inv_inertia: F64 "inv_inertia" false,
            material: U16 "material" false
        )
    };
}

macro_rules! core_refs {
    ($s:expr; $($f:ident : $k:ident $n:literal $o:literal),*) => {
        vec![$(CoreColumn { name: $n, output: $o, col: ColumnRef::$k(&$s.$f) }),*]
    };
}

macro_rules! core_muts {
    ($s:expr; $($f:ident : $k:ident $n:literal $o:literal),*) => {
        vec![$(CoreColumn { name: $n, output: $o, col: ColumnMut::$k(&mut $s.$f) }),*]
    };
}

/// All spheres of a run.
#[derive(Debug, Clone, Default)]
pub struct Particles {
    pub id: Vec<u64>,
    pub x: Vec<V3>,
    pub v: Vec<V3>,
    /// Angular velocity.
    pub w: Vec<V3>,
    pub f: Vec<V3>,
    /// Torque.
    pub t: Vec<V3>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    pub inv_mass: Vec<f64>,
    /// 1 / (2/5 m r^2).
    pub inv_inertia: Vec<f64>,
    pub material: Vec<u16>,
    /// The registered columns (allocated when a configured model asks).
    pub props: Registry,
    pub next_id: u64,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Adds one sphere of the given radius, density and material at rest-free state.
    pub fn push(&mut self, x: V3, v: V3, radius: f64, density: f64, material: u16) -> u64 {
        let m = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        let id = self.next_id;
        self.next_id += 1;
        self.id.push(id);
        self.x.push(x);
        self.v.push(v);
        self.w.push(V3::zeros());
        self.f.push(V3::zeros());
        self.t.push(V3::zeros());
        self.radius.push(radius);
        self.mass.push(m);
        self.inv_mass.push(1.0 / m);
        self.inv_inertia.push(1.0 / (0.4 * m * radius * radius));
        self.material.push(material);
        self.props.push_defaults();
        id
    }

    /// The core columns, in their declared order.
    pub fn core_columns(&self) -> Vec<CoreColumn<ColumnRef<'_>>> {
        core_columns!(core_refs, self)
    }

    /// The core columns, mutable.
    pub fn core_columns_mut(&mut self) -> Vec<CoreColumn<ColumnMut<'_>>> {
        core_columns!(core_muts, self)
    }

    /// Reorders every per-particle array (core and registered): new particle k is old particle
    /// `order[k]`; particles not named in `order` are dropped.
    pub fn permute(&mut self, order: &[u32]) {
        for mut c in self.core_columns_mut() {
            c.col.permute(order);
        }
        for c in self.props.columns_mut() {
            c.data.column_mut().permute(order);
        }
    }

    /// Appends particle i's entry of every column (core, then registered) in `pack`'s
    /// encoding: what an MPI migration sends.
    pub fn pack(&self, i: usize, out: &mut Vec<u8>) {
        for c in self.core_columns() {
            c.col.pack(i, out);
        }
        for c in self.props.columns() {
            c.data.column().pack(i, out);
        }
    }

    /// Appends a particle packed by `pack` on a run with the same columns; returns the bytes
    /// read.
    pub fn unpack_push(&mut self, b: &[u8]) -> usize {
        let mut at = 0;
        for mut c in self.core_columns_mut() {
            let s = crate::dem::state::packed_size(c.col.kind());
            c.col.unpack_push(&b[at..at + s]);
            at += s;
        }
        for c in self.props.columns_mut() {
            let mut col = c.data.column_mut();
            let s = crate::dem::state::packed_size(col.kind());
            col.unpack_push(&b[at..at + s]);
            at += s;
        }
        at
    }

    /// Total kinetic energy, translational plus rotational.
    pub fn kinetic_energy(&self) -> f64 {
        let mut e = 0.0;
        for i in 0..self.len() {
            e += 0.5 * self.mass[i] * self.v[i].norm_squared()
                + 0.5 / self.inv_inertia[i] * self.w[i].norm_squared();
        }
        e
    }

    pub fn max_radius(&self) -> f64 {
        self.radius.iter().cloned().fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A particle packed by index and unpacked into another run with the same columns (what
    /// an MPI migration does) carries every core and registered column bit for bit.
    #[test]
    fn pack_unpack_moves_every_column() {
        let mut a = Particles::default();
        a.push(
            V3::new(1.0, 2.0, 3.0),
            V3::new(-1.0, 0.5, 0.25),
            1e-3,
            2500.0,
            1,
        );
        a.push(
            V3::new(4.0, 5.0, 6.0),
            V3::new(0.1, 0.2, 0.3),
            2e-3,
            1000.0,
            0,
        );
        a.w[1] = V3::new(7.0, 8.0, 9.0);
        let cell = a.props.register("cell", u32::MAX, true, 2).unwrap();
        let flag = a.props.register("flag", false, false, 2).unwrap();
        let beta = a.props.register("beta", 0.0, true, 2).unwrap();
        a.props.get_mut(cell)[1] = 42;
        a.props.get_mut(flag)[1] = true;
        a.props.get_mut(beta)[1] = 0.125;
        let mut b = Particles::default();
        b.props.register("cell", u32::MAX, true, 0).unwrap();
        b.props.register("flag", false, false, 0).unwrap();
        b.props.register("beta", 0.0, true, 0).unwrap();
        let mut bytes = Vec::new();
        a.pack(1, &mut bytes);
        assert_eq!(b.unpack_push(&bytes), bytes.len());
        assert_eq!(b.len(), 1);
        assert_eq!(
            (b.id[0], b.x[0], b.v[0], b.w[0]),
            (a.id[1], a.x[1], a.v[1], a.w[1])
        );
        assert_eq!(
            (b.radius[0], b.mass[0], b.material[0]),
            (a.radius[1], a.mass[1], 0)
        );
        assert_eq!(b.props.get(cell), &[42]);
        assert_eq!(b.props.get(flag), &[true]);
        assert_eq!(b.props.get(beta), &[0.125]);
    }
}
