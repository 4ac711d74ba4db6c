//! The per-particle state registry: every per-particle array is a named, typed column, declared
//! once, so that the neighbour build's reorder, restart files, VTK output and (later) MPI
//! migration carry it without anyone listing it again.
//!
//! Two kinds of column:
//! - the core columns (position, velocity, ..., id), typed fields of `Particles` that the hot
//!   loops read as flat slices, declared once in `Particles::columns` / `columns_mut`;
//! - registered columns (`Registry`), allocated when a configured model asks for them
//!   (`register`), addressed by a typed handle `Prop<T>` that gives the same flat slices.
//!
//! Value kinds: f64, vector (V3), u32 (integers: cell indices), u64, u16 and flags (bool).

use anyhow::{bail, Result};
use nalgebra::Vector3;
use std::marker::PhantomData;

type V3 = Vector3<f64>;

/// The value kind of a column, as named in restart files and error messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    F64,
    V3,
    U64,
    U32,
    U16,
    Flag,
}

impl Kind {
    /// The kind's name ("f64", "vector", ...).
    pub fn name(self) -> &'static str {
        match self {
            Kind::F64 => "f64",
            Kind::V3 => "vector",
            Kind::U64 => "u64",
            Kind::U32 => "u32",
            Kind::U16 => "u16",
            Kind::Flag => "flag",
        }
    }

    /// The kind of a restart file's tag (the inverse of `tag`).
    pub fn from_tag(t: u64) -> Option<Kind> {
        [
            Kind::F64,
            Kind::V3,
            Kind::U64,
            Kind::U32,
            Kind::U16,
            Kind::Flag,
        ]
        .into_iter()
        .find(|k| k.tag() == t)
    }

    /// A stable number for restart files.
    pub fn tag(self) -> u64 {
        match self {
            Kind::F64 => 1,
            Kind::V3 => 2,
            Kind::U64 => 3,
            Kind::U32 => 4,
            Kind::U16 => 5,
            Kind::Flag => 6,
        }
    }
}

/// A borrowed column of any kind.
#[derive(Debug, Clone, Copy)]
pub enum ColumnRef<'a> {
    F64(&'a [f64]),
    V3(&'a [V3]),
    U64(&'a [u64]),
    U32(&'a [u32]),
    U16(&'a [u16]),
    Flag(&'a [bool]),
}

/// A mutably borrowed column of any kind (resizable: restart reads replace it).
#[derive(Debug)]
pub enum ColumnMut<'a> {
    F64(&'a mut Vec<f64>),
    V3(&'a mut Vec<V3>),
    U64(&'a mut Vec<u64>),
    U32(&'a mut Vec<u32>),
    U16(&'a mut Vec<u16>),
    Flag(&'a mut Vec<bool>),
}

/// Runs `$body` with `$v` bound to the vector inside a `ColumnRef`/`ColumnMut`.
macro_rules! on_column {
    ($t:ident, $c:expr, |$v:ident| $body:expr) => {
        match $c {
            $t::F64($v) => $body,
            $t::V3($v) => $body,
            $t::U64($v) => $body,
            $t::U32($v) => $body,
            $t::U16($v) => $body,
            $t::Flag($v) => $body,
        }
    };
}

impl ColumnRef<'_> {
    pub fn kind(&self) -> Kind {
        match self {
            ColumnRef::F64(_) => Kind::F64,
            ColumnRef::V3(_) => Kind::V3,
            ColumnRef::U64(_) => Kind::U64,
            ColumnRef::U32(_) => Kind::U32,
            ColumnRef::U16(_) => Kind::U16,
            ColumnRef::Flag(_) => Kind::Flag,
        }
    }

    pub fn len(&self) -> usize {
        on_column!(ColumnRef, self, |v| v.len())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Appends the little-endian bytes of entry i (8 bytes per number, 24 per vector): the
    /// per-particle record that restart files and MPI migration pack.
    pub fn pack(&self, i: usize, out: &mut Vec<u8>) {
        match self {
            ColumnRef::F64(v) => out.extend_from_slice(&v[i].to_le_bytes()),
            ColumnRef::V3(v) => v[i]
                .iter()
                .for_each(|c| out.extend_from_slice(&c.to_le_bytes())),
            ColumnRef::U64(v) => out.extend_from_slice(&v[i].to_le_bytes()),
            ColumnRef::U32(v) => out.extend_from_slice(&(v[i] as u64).to_le_bytes()),
            ColumnRef::U16(v) => out.extend_from_slice(&(v[i] as u64).to_le_bytes()),
            ColumnRef::Flag(v) => out.extend_from_slice(&(v[i] as u64).to_le_bytes()),
        }
    }
}

/// Bytes of one entry of a kind in `pack`'s encoding.
pub fn packed_size(kind: Kind) -> usize {
    if kind == Kind::V3 {
        24
    } else {
        8
    }
}

impl ColumnMut<'_> {
    pub fn kind(&self) -> Kind {
        self.as_ref().kind()
    }

    pub fn as_ref(&self) -> ColumnRef<'_> {
        match self {
            ColumnMut::F64(v) => ColumnRef::F64(v),
            ColumnMut::V3(v) => ColumnRef::V3(v),
            ColumnMut::U64(v) => ColumnRef::U64(v),
            ColumnMut::U32(v) => ColumnRef::U32(v),
            ColumnMut::U16(v) => ColumnRef::U16(v),
            ColumnMut::Flag(v) => ColumnRef::Flag(v),
        }
    }

    /// New entry k is old entry `order[k]`; entries not named are dropped.
    pub fn permute(&mut self, order: &[u32]) {
        on_column!(ColumnMut, self, |v| **v = gather(v, order))
    }

    pub fn clear(&mut self) {
        on_column!(ColumnMut, self, |v| v.clear())
    }

    /// Appends one entry decoded from `pack`'s encoding (`b` holds exactly `packed_size`).
    pub fn unpack_push(&mut self, b: &[u8]) {
        let num = |k: usize| u64::from_le_bytes(b[8 * k..8 * k + 8].try_into().unwrap());
        let real = |k: usize| f64::from_bits(num(k));
        match self {
            ColumnMut::F64(v) => v.push(real(0)),
            ColumnMut::V3(v) => v.push(V3::new(real(0), real(1), real(2))),
            ColumnMut::U64(v) => v.push(num(0)),
            ColumnMut::U32(v) => v.push(num(0) as u32),
            ColumnMut::U16(v) => v.push(num(0) as u16),
            ColumnMut::Flag(v) => v.push(num(0) != 0),
        }
    }
}

/// `out[k] = src[order[k]]`.
pub fn gather<T: Copy>(src: &[T], order: &[u32]) -> Vec<T> {
    order.iter().map(|&o| src[o as usize]).collect()
}

/// A value type a registered column may hold.
pub trait Value: Copy + PartialEq + std::fmt::Debug + Send + Sync + 'static {
    const KIND: Kind;
    fn storage(default: Self, values: Vec<Self>) -> Storage;
    fn values(s: &Storage) -> Option<&Vec<Self>>;
    fn values_mut(s: &mut Storage) -> Option<&mut Vec<Self>>;
}

/// A registered column's values and the value new particles get.
#[derive(Debug, Clone, PartialEq)]
pub enum Storage {
    F64(f64, Vec<f64>),
    V3(V3, Vec<V3>),
    U32(u32, Vec<u32>),
    Flag(bool, Vec<bool>),
}

macro_rules! value_kind {
    ($t:ty, $kind:ident) => {
        impl Value for $t {
            const KIND: Kind = Kind::$kind;
            fn storage(default: Self, values: Vec<Self>) -> Storage {
                Storage::$kind(default, values)
            }
            fn values(s: &Storage) -> Option<&Vec<Self>> {
                match s {
                    Storage::$kind(_, v) => Some(v),
                    _ => None,
                }
            }
            fn values_mut(s: &mut Storage) -> Option<&mut Vec<Self>> {
                match s {
                    Storage::$kind(_, v) => Some(v),
                    _ => None,
                }
            }
        }
    };
}
value_kind!(f64, F64);
value_kind!(V3, V3);
value_kind!(u32, U32);
value_kind!(bool, Flag);

impl Storage {
    pub fn kind(&self) -> Kind {
        match self {
            Storage::F64(..) => Kind::F64,
            Storage::V3(..) => Kind::V3,
            Storage::U32(..) => Kind::U32,
            Storage::Flag(..) => Kind::Flag,
        }
    }

    pub fn column(&self) -> ColumnRef<'_> {
        match self {
            Storage::F64(_, v) => ColumnRef::F64(v),
            Storage::V3(_, v) => ColumnRef::V3(v),
            Storage::U32(_, v) => ColumnRef::U32(v),
            Storage::Flag(_, v) => ColumnRef::Flag(v),
        }
    }

    pub fn column_mut(&mut self) -> ColumnMut<'_> {
        match self {
            Storage::F64(_, v) => ColumnMut::F64(v),
            Storage::V3(_, v) => ColumnMut::V3(v),
            Storage::U32(_, v) => ColumnMut::U32(v),
            Storage::Flag(_, v) => ColumnMut::Flag(v),
        }
    }

    /// The default value as a one-entry column (restart files store it so).
    pub fn default_column(&self) -> ColumnRef<'_> {
        match self {
            Storage::F64(d, _) => ColumnRef::F64(std::slice::from_ref(d)),
            Storage::V3(d, _) => ColumnRef::V3(std::slice::from_ref(d)),
            Storage::U32(d, _) => ColumnRef::U32(std::slice::from_ref(d)),
            Storage::Flag(d, _) => ColumnRef::Flag(std::slice::from_ref(d)),
        }
    }

    /// An empty storage of a kind with the default decoded from `pack`'s encoding.
    pub fn empty(kind: Kind, default: &[u8]) -> Option<Storage> {
        let num = u64::from_le_bytes(default[..8].try_into().ok()?);
        let real = |k: usize| {
            f64::from_bits(u64::from_le_bytes(
                default[8 * k..8 * k + 8].try_into().unwrap(),
            ))
        };
        Some(match kind {
            Kind::F64 => Storage::F64(real(0), Vec::new()),
            Kind::V3 => Storage::V3(V3::new(real(0), real(1), real(2)), Vec::new()),
            Kind::U32 => Storage::U32(num as u32, Vec::new()),
            Kind::Flag => Storage::Flag(num != 0, Vec::new()),
            Kind::U64 | Kind::U16 => return None,
        })
    }

    fn push_default(&mut self) {
        match self {
            Storage::F64(d, v) => v.push(*d),
            Storage::V3(d, v) => v.push(*d),
            Storage::U32(d, v) => v.push(*d),
            Storage::Flag(d, v) => v.push(*d),
        }
    }
}

/// Typed handle to a registered column.
pub struct Prop<T> {
    index: usize,
    _t: PhantomData<fn() -> T>,
}

impl<T> Clone for Prop<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Prop<T> {}
impl<T> PartialEq for Prop<T> {
    fn eq(&self, o: &Self) -> bool {
        self.index == o.index
    }
}
impl<T> Eq for Prop<T> {}
impl<T> std::fmt::Debug for Prop<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Prop({})", self.index)
    }
}

/// One registered column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub name: String,
    /// Written to the VTK particle files.
    pub output: bool,
    pub data: Storage,
}

/// The registered columns but one, read (see `Registry::split_mut`).
pub struct View<'a> {
    skip: usize,
    before: &'a [Column],
    after: &'a [Column],
}

impl<'a> View<'a> {
    /// The values of a column other than the one split off.
    pub fn get<T: Value>(&self, p: Prop<T>) -> &'a [T] {
        let c = match p.index.cmp(&self.skip) {
            std::cmp::Ordering::Less => &self.before[p.index],
            std::cmp::Ordering::Greater => &self.after[p.index - self.skip - 1],
            std::cmp::Ordering::Equal => panic!("column {p:?} is the one borrowed mutably"),
        };
        T::values(&c.data).expect("a Prop's kind is fixed at registration")
    }
}

/// The registered per-particle columns, each allocated only once some model registers it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Registry {
    cols: Vec<Column>,
}

impl Registry {
    /// Registers (or finds, by name) a column with the value new particles get, sized for `n`
    /// particles; `output` marks it for the VTK files. An existing column of another kind (a
    /// restart file's) is an error naming both kinds.
    pub fn register<T: Value>(
        &mut self,
        name: &str,
        default: T,
        output: bool,
        n: usize,
    ) -> Result<Prop<T>> {
        if let Some(i) = self.cols.iter().position(|c| c.name == name) {
            let kind = self.cols[i].data.kind();
            if kind != T::KIND {
                bail!(
                    "per-particle property `{name}`: holds {} values (from a restart file?): expected {}",
                    kind.name(),
                    T::KIND.name()
                );
            }
            self.cols[i].output = output;
            return Ok(Prop {
                index: i,
                _t: PhantomData,
            });
        }
        self.cols.push(Column {
            name: name.to_string(),
            output,
            data: T::storage(default, vec![default; n]),
        });
        Ok(Prop {
            index: self.cols.len() - 1,
            _t: PhantomData,
        })
    }

    /// The handle of a registered column, if it exists with this kind.
    pub fn find<T: Value>(&self, name: &str) -> Option<Prop<T>> {
        let i = self.cols.iter().position(|c| c.name == name)?;
        (self.cols[i].data.kind() == T::KIND).then_some(Prop {
            index: i,
            _t: PhantomData,
        })
    }

    /// The values of a column, one per particle.
    pub fn get<T: Value>(&self, p: Prop<T>) -> &[T] {
        T::values(&self.cols[p.index].data).expect("a Prop's kind is fixed at registration")
    }

    /// The values of a column, mutable (a slice: the particle count is the registry's).
    pub fn get_mut<T: Value>(&mut self, p: Prop<T>) -> &mut [T] {
        T::values_mut(&mut self.cols[p.index].data).expect("a Prop's kind is fixed at registration")
    }

    /// One column mutable and a read view of all the others, at once.
    pub fn split_mut<T: Value>(&mut self, m: Prop<T>) -> (&mut [T], View<'_>) {
        let (before, rest) = self.cols.split_at_mut(m.index);
        let (this, after) = rest.split_first_mut().expect("a Prop indexes its registry");
        (
            T::values_mut(&mut this.data).expect("a Prop's kind is fixed at registration"),
            View {
                skip: m.index,
                before,
                after,
            },
        )
    }

    /// Every registered column, in registration order.
    pub fn columns(&self) -> &[Column] {
        &self.cols
    }

    /// Every registered column, mutable (restart reads fill them).
    pub fn columns_mut(&mut self) -> &mut [Column] {
        &mut self.cols
    }

    /// Adds a column read from a restart file (kept until a model registers it by name).
    pub fn adopt(&mut self, c: Column) {
        self.cols.push(c);
    }

    /// Number of registered columns.
    pub fn len(&self) -> usize {
        self.cols.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cols.is_empty()
    }

    pub(crate) fn push_defaults(&mut self) {
        self.cols.iter_mut().for_each(|c| c.data.push_default());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Registration finds by name, refuses another kind; permute and pack/unpack round-trip.
    #[test]
    fn register_permute_and_pack() {
        let mut r = Registry::default();
        let a = r.register("a", 1.5f64, true, 3).unwrap();
        let c = r.register("cell", u32::MAX, false, 3).unwrap();
        assert_eq!(r.register("a", 0.0f64, true, 3).unwrap(), a);
        assert!(r.register("a", V3::zeros(), true, 3).is_err());
        r.get_mut(a).copy_from_slice(&[1.0, 2.0, 3.0]);
        r.get_mut(c)[1] = 7;
        for col in r.columns_mut() {
            col.data.column_mut().permute(&[2, 1]);
        }
        assert_eq!(r.get(a), &[3.0, 2.0]);
        assert_eq!(r.get(c), &[u32::MAX, 7]);
        let mut bytes = Vec::new();
        r.columns()[1].data.column().pack(1, &mut bytes);
        let mut back = Storage::U32(0, Vec::new());
        back.column_mut().unpack_push(&bytes);
        assert_eq!(back, Storage::U32(0, vec![7]));
    }
}
