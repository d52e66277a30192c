//! The wire format, described once: every sample type's fields (name, offset,
//! kind) as a table declared together with the struct ([`wire!`](crate::wire)), so
//! it cannot drift from the layout. On it: a decoder for any sample's bytes
//! ([`to_json`]), the first difference between two samples of a type
//! ([`first_difference`]), the check that each coded byte holds a named value
//! ([`first_invalid`]), and the C and Python bindings (`crate::bindings`).
//!
//! Only fixed-size integers and floats cross the wire. A `bool` or an enum is a
//! [`Byte`]: one `u8` with its values named ([`ByteCode`]), so a foreign writer's
//! out-of-range byte is a value to reject, never undefined behaviour. Every byte of
//! a sample is a field (holes are explicit `_reserved` fields, zero): a sample's
//! bytes are fully defined, and two samples compare byte for byte.

use core::marker::PhantomData;

use iceoryx2::prelude::ZeroCopySend;
use serde_json::Value;

/// A fixed-size number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scalar {
    U8,
    U16,
    U32,
    U64,
    F32,
    F64,
}

impl Scalar {
    pub const fn size(self) -> usize {
        match self {
            Self::U8 => 1,
            Self::U16 => 2,
            Self::U32 | Self::F32 => 4,
            Self::U64 | Self::F64 => 8,
        }
    }

    /// The type's name in Rust (and in iceoryx2's type names).
    pub const fn rust_name(self) -> &'static str {
        match self {
            Self::U8 => "u8",
            Self::U16 => "u16",
            Self::U32 => "u32",
            Self::U64 => "u64",
            Self::F32 => "f32",
            Self::F64 => "f64",
        }
    }

    fn decode(self, bytes: &[u8]) -> Value {
        let le = |n: usize| {
            let mut raw = [0u8; 8];
            raw[..n].copy_from_slice(&bytes[..n]);
            u64::from_ne_bytes(raw)
        };
        let float = |x: f64| {
            serde_json::Number::from_f64(x)
                .map(Value::Number)
                .unwrap_or_else(|| Value::String(x.to_string()))
        };
        match self {
            Self::U8 | Self::U16 | Self::U32 | Self::U64 => Value::from(le(self.size())),
            Self::F32 => float(f64::from(f32::from_bits(le(4) as u32))),
            Self::F64 => float(f64::from_bits(le(8))),
        }
    }
}

/// A byte whose values are named: an enum's discriminants, or `bool`'s 0 and 1.
#[derive(Debug, PartialEq, Eq)]
pub struct Codes {
    pub name: &'static str,
    pub values: &'static [(&'static str, u8)],
}

impl Codes {
    pub fn name_of(&self, raw: u8) -> Option<&'static str> {
        self.values.iter().find(|(_, v)| *v == raw).map(|(n, _)| *n)
    }
}

/// What a field holds.
#[derive(Debug, PartialEq, Eq)]
pub enum Kind {
    Scalar(Scalar),
    /// A [`Byte`]: one `u8` that must be one of the named values.
    Code(&'static Codes),
    Array {
        elem: &'static Kind,
        len: usize,
    },
    Struct(&'static TypeInfo),
}

impl Kind {
    pub const fn size(&self) -> usize {
        match self {
            Self::Scalar(s) => s.size(),
            Self::Code(_) => 1,
            Self::Array { elem, len } => elem.size() * *len,
            Self::Struct(info) => info.size,
        }
    }

    /// Whether a [`Kind::Code`] is anywhere inside.
    fn has_codes(&self) -> bool {
        match self {
            Self::Scalar(_) => false,
            Self::Code(_) => true,
            Self::Array { elem, .. } => elem.has_codes(),
            Self::Struct(info) => info.fields.iter().any(|f| f.kind.has_codes()),
        }
    }
}

/// One field of a wire type.
#[derive(Debug, PartialEq, Eq)]
pub struct Field {
    pub name: &'static str,
    pub offset: usize,
    pub kind: Kind,
}

/// A wire type's layout.
#[derive(Debug, PartialEq, Eq)]
pub struct TypeInfo {
    /// The Rust (and C, Python) struct name.
    pub name: &'static str,
    /// The iceoryx2 type name services are created with.
    pub type_name: &'static str,
    pub size: usize,
    pub align: usize,
    pub fields: &'static [Field],
}

/// Whether the fields of `info` follow each other with no gap and end at its size:
/// every byte of the type belongs to exactly one field. Asserted at compile time for
/// every wire type.
pub const fn is_dense(info: &TypeInfo) -> bool {
    let mut end = 0;
    let mut i = 0;
    while i < info.fields.len() {
        if info.fields[i].offset != end {
            return false;
        }
        end += info.fields[i].kind.size();
        i += 1;
    }
    end == info.size
}

/// A type that can be a field of a wire type.
pub trait WireField {
    const KIND: Kind;
}

macro_rules! scalar_fields {
    ($($t:ty => $s:ident),*) => {$(
        impl WireField for $t {
            const KIND: Kind = Kind::Scalar(Scalar::$s);
        }
    )*};
}

scalar_fields!(u8 => U8, u16 => U16, u32 => U32, u64 => U64, f32 => F32, f64 => F64);

impl<T: WireField, const N: usize> WireField for [T; N] {
    const KIND: Kind = Kind::Array {
        elem: &T::KIND,
        len: N,
    };
}

/// A sample type (or a struct inside one) on the wire: `#[repr(C)]`, no padding,
/// its fields described by [`WireType::INFO`]. Declared with [`wire!`](crate::wire).
pub trait WireType: WireField + ZeroCopySend + Copy + 'static {
    const INFO: TypeInfo;

    /// The sample's bytes, exactly as they are in shared memory.
    fn as_bytes(&self) -> &[u8] {
        // SAFETY: a wire type has no padding (`is_dense`, asserted at compile time
        // when it is declared) and only integer and float fields, so each of its
        // `size_of::<Self>()` bytes is initialised.
        unsafe {
            core::slice::from_raw_parts((self as *const Self).cast::<u8>(), size_of::<Self>())
        }
    }
}

/// Declares wire types: each struct `#[repr(C)]` and `ZeroCopySend` with its
/// iceoryx2 type name, its [`WireType::INFO`] built from the fields as declared
/// (offsets from `offset_of!`), and a compile-time assertion that the fields cover
/// every byte.
macro_rules! wire {
    ($(
        $(#[doc = $doc:literal])*
        #[derive($($derive:ident),*)]
        #[type_name($type_name:literal)]
        pub struct $name:ident {
            $($(#[doc = $fdoc:literal])* $fvis:vis $field:ident: $fty:ty),* $(,)?
        }
    )*) => {$(
        $(#[doc = $doc])*
        #[derive(ZeroCopySend, $($derive),*)]
        #[type_name($type_name)]
        #[repr(C)]
        pub struct $name {
            $($(#[doc = $fdoc])* $fvis $field: $fty),*
        }

        impl $crate::wire::WireType for $name {
            const INFO: $crate::wire::TypeInfo = $crate::wire::TypeInfo {
                name: stringify!($name),
                type_name: $type_name,
                size: size_of::<$name>(),
                align: align_of::<$name>(),
                fields: &[$($crate::wire::Field {
                    name: stringify!($field),
                    offset: core::mem::offset_of!($name, $field),
                    kind: <$fty as $crate::wire::WireField>::KIND,
                }),*],
            };
        }

        impl $crate::wire::WireField for $name {
            const KIND: $crate::wire::Kind =
                $crate::wire::Kind::Struct(&<$name as $crate::wire::WireType>::INFO);
        }

        const _: () = assert!(
            $crate::wire::is_dense(&<$name as $crate::wire::WireType>::INFO),
            concat!(stringify!($name), " has padding: add a _reserved field")
        );
    )*};
}
pub(crate) use wire;

/// A value stored in one byte with named values ([`Byte`]).
pub trait ByteCode: Copy + 'static {
    const CODES: Codes;
    fn to_byte(self) -> u8;
    /// `None` for a byte that names no value.
    fn from_byte(byte: u8) -> Option<Self>;
}

impl ByteCode for bool {
    const CODES: Codes = Codes {
        name: "bool",
        values: &[("false", 0), ("true", 1)],
    };
    fn to_byte(self) -> u8 {
        u8::from(self)
    }
    fn from_byte(byte: u8) -> Option<Self> {
        match byte {
            0 => Some(false),
            1 => Some(true),
            _ => None,
        }
    }
}

/// Declares enums stored as a [`Byte`]: `#[repr(u8)]`, each discriminant explicit and
/// named in [`ByteCode::CODES`] (and so in the bindings).
macro_rules! byte_codes {
    ($(
        $(#[doc = $doc:literal])*
        pub enum $name:ident {
            $($(#[$vmeta:meta])* $variant:ident = $value:literal),* $(,)?
        }
    )*) => {$(
        $(#[doc = $doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
        #[repr(u8)]
        pub enum $name {
            $($(#[$vmeta])* $variant = $value),*
        }

        impl $crate::wire::ByteCode for $name {
            const CODES: $crate::wire::Codes = $crate::wire::Codes {
                name: stringify!($name),
                values: &[$((stringify!($variant), $value)),*],
            };
            fn to_byte(self) -> u8 {
                self as u8
            }
            fn from_byte(byte: u8) -> Option<Self> {
                match byte {
                    $($value => Some(Self::$variant),)*
                    _ => None,
                }
            }
        }
    )*};
}
pub(crate) use byte_codes;

/// A `bool` or an enum on the wire: one byte. Reading it never trusts the byte:
/// [`Byte::get`] is `None` for a value it does not name. The runtime rejects (and
/// counts) a received sample with such a byte, so a delivered sample's
/// [`Byte::value`] is what was sent.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
#[repr(transparent)]
pub struct Byte<T> {
    raw: u8,
    _value: PhantomData<T>,
}

// SAFETY: one `u8`; `PhantomData` occupies nothing.
unsafe impl<T> ZeroCopySend for Byte<T> {}

impl<T: ByteCode> Byte<T> {
    pub fn new(value: T) -> Self {
        Self::from_raw(value.to_byte())
    }

    /// Any byte, named or not (a foreign writer's, a test's).
    pub const fn from_raw(raw: u8) -> Self {
        Self {
            raw,
            _value: PhantomData,
        }
    }

    pub const fn raw(self) -> u8 {
        self.raw
    }

    pub fn get(self) -> Option<T> {
        T::from_byte(self.raw)
    }
}

impl<T: ByteCode + Default> Byte<T> {
    /// The value; `T::default()` for a byte that names none (which a received
    /// sample never holds: the runtime rejects it).
    pub fn value(self) -> T {
        self.get().unwrap_or_default()
    }
}

impl<T: ByteCode> From<T> for Byte<T> {
    fn from(value: T) -> Self {
        Self::new(value)
    }
}

impl<T: ByteCode + Default> Default for Byte<T> {
    fn default() -> Self {
        Self::new(T::default())
    }
}

impl<T: ByteCode + PartialEq> PartialEq<T> for Byte<T> {
    fn eq(&self, other: &T) -> bool {
        self.get().as_ref() == Some(other)
    }
}

impl<T: ByteCode + core::fmt::Debug> core::fmt::Debug for Byte<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.get() {
            Some(value) => value.fmt(f),
            None => write!(f, "{}({})?", T::CODES.name, self.raw),
        }
    }
}

impl<T: ByteCode> WireField for Byte<T> {
    const KIND: Kind = Kind::Code(&T::CODES);
}

/// The bytes of one field of a type: the leaf where two samples differ, or the
/// coded byte that names no value.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FieldValue {
    /// `pose.position[2]`, `returns[17].range_m`.
    pub path: String,
    pub offset: usize,
    pub value: Value,
}

/// Calls `visit(path, offset, kind)` for every scalar and coded byte of `info`, in
/// offset order; stops when it returns `false`. Arrays and structs without codes
/// are skipped when `codes_only`.
fn walk(
    info: &TypeInfo,
    base: usize,
    prefix: &str,
    codes_only: bool,
    visit: &mut dyn FnMut(&str, usize, &Kind) -> bool,
) -> bool {
    info.fields.iter().all(|field| {
        let path = if prefix.is_empty() {
            field.name.to_owned()
        } else {
            format!("{prefix}.{}", field.name)
        };
        walk_kind(&field.kind, base + field.offset, &path, codes_only, visit)
    })
}

fn walk_kind(
    kind: &Kind,
    offset: usize,
    path: &str,
    codes_only: bool,
    visit: &mut dyn FnMut(&str, usize, &Kind) -> bool,
) -> bool {
    if codes_only && !kind.has_codes() {
        return true;
    }
    match kind {
        Kind::Scalar(_) | Kind::Code(_) => visit(path, offset, kind),
        Kind::Array { elem, len } => (0..*len).all(|i| {
            walk_kind(
                elem,
                offset + i * elem.size(),
                &format!("{path}[{i}]"),
                codes_only,
                visit,
            )
        }),
        Kind::Struct(info) => walk(info, offset, path, codes_only, visit),
    }
}

/// The value of the leaf `kind` at the front of `bytes`.
fn leaf_value(kind: &Kind, bytes: &[u8]) -> Value {
    match kind {
        Kind::Scalar(s) => s.decode(bytes),
        Kind::Code(codes) => codes
            .name_of(bytes[0])
            .map_or_else(|| Value::from(bytes[0]), Value::from),
        Kind::Array { .. } | Kind::Struct(_) => unreachable!("not a leaf"),
    }
}

fn decode_kind(kind: &Kind, bytes: &[u8]) -> Value {
    match kind {
        Kind::Scalar(_) | Kind::Code(_) => leaf_value(kind, bytes),
        Kind::Array { elem, len } => Value::Array(
            (0..*len)
                .map(|i| decode_kind(elem, &bytes[i * elem.size()..]))
                .collect(),
        ),
        Kind::Struct(info) => Value::Object(
            info.fields
                .iter()
                .map(|f| (f.name.to_owned(), decode_kind(&f.kind, &bytes[f.offset..])))
                .collect(),
        ),
    }
}

fn check_len(info: &TypeInfo, bytes: &[u8]) -> Result<(), String> {
    if bytes.len() == info.size {
        Ok(())
    } else {
        Err(format!(
            "{} is {} bytes, got {}",
            info.name,
            info.size,
            bytes.len()
        ))
    }
}

/// A sample's bytes as JSON: an object per struct, an array per array, numbers, and
/// a coded byte's name (its number when it names nothing). A non-finite float is a
/// string (`"NaN"`, `"inf"`).
pub fn to_json(info: &'static TypeInfo, bytes: &[u8]) -> Result<Value, String> {
    check_len(info, bytes)?;
    Ok(decode_kind(&Kind::Struct(info), bytes))
}

/// The first field (in offset order) whose bytes differ between `a` and `b`, two
/// samples of `info`, with both values; `None` when they are byte-identical.
pub fn first_difference(
    info: &TypeInfo,
    a: &[u8],
    b: &[u8],
) -> Result<Option<(FieldValue, FieldValue)>, String> {
    check_len(info, a)?;
    check_len(info, b)?;
    let mut found = None;
    walk(info, 0, "", false, &mut |path, offset, kind| {
        let end = offset + kind.size();
        if a[offset..end] == b[offset..end] {
            return true;
        }
        let at = |bytes: &[u8]| FieldValue {
            path: path.to_owned(),
            offset,
            value: leaf_value(kind, &bytes[offset..end]),
        };
        found = Some((at(a), at(b)));
        false
    });
    Ok(found)
}

/// The first coded byte of `sample` that names no value (a `bool` that is neither
/// 0 nor 1, an enum's unknown discriminant).
pub fn first_invalid<T: WireType>(sample: &T) -> Option<FieldValue> {
    let bytes = sample.as_bytes();
    let mut found = None;
    walk(&T::INFO, 0, "", true, &mut |path, offset, kind| {
        let Kind::Code(codes) = kind else { return true };
        if codes.name_of(bytes[offset]).is_some() {
            return true;
        }
        found = Some(FieldValue {
            path: path.to_owned(),
            offset,
            value: Value::from(bytes[offset]),
        });
        false
    });
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FixedName, Header, MocapPose, Pose};

    #[test]
    fn fields_cover_every_byte_of_every_type_once() {
        let (types, _) = crate::bindings::wire_types();
        assert!(types.len() > 20, "{} types", types.len());
        for info in types {
            let mut covered = vec![0u32; info.size];
            walk(info, 0, "", false, &mut |_, offset, kind| {
                for byte in &mut covered[offset..offset + kind.size()] {
                    *byte += 1;
                }
                true
            });
            let wrong: Vec<usize> = (0..info.size).filter(|&i| covered[i] != 1).collect();
            assert!(
                wrong.is_empty(),
                "{}: bytes {wrong:?} not covered once",
                info.name
            );
            assert_eq!(info.size % info.align, 0, "{}", info.name);
        }
    }

    fn pose() -> MocapPose {
        MocapPose {
            header: Header::new(7, 3, 0, 1_000),
            body: FixedName::new("drone-1").unwrap(),
            pose: Pose {
                position: [1.0, 2.0, 3.0],
                orientation: [1.0, 0.0, 0.0, 0.0],
            },
            valid: true.into(),
            ..Default::default()
        }
    }

    #[test]
    fn decodes_a_sample_to_json() {
        let json = to_json(&MocapPose::INFO, pose().as_bytes()).unwrap();
        assert_eq!(json["header"]["seq"], 3);
        assert_eq!(json["pose"]["position"][2], 3.0);
        assert_eq!(json["valid"], "true");
        assert_eq!(json["body"]["len"], 7);
        assert!(to_json(&MocapPose::INFO, &[0; 3]).is_err());
    }

    #[test]
    fn reports_the_first_differing_field() {
        let (a, mut b) = (pose(), pose());
        assert_eq!(
            first_difference(&MocapPose::INFO, a.as_bytes(), b.as_bytes()),
            Ok(None)
        );
        b.pose.position[1] = 2.5;
        b.valid = false.into();
        let (x, y) = first_difference(&MocapPose::INFO, a.as_bytes(), b.as_bytes())
            .unwrap()
            .unwrap();
        assert_eq!((x.path.as_str(), x.offset), ("pose.position[1]", 72));
        assert_eq!((x.value, y.value), (Value::from(2.0), Value::from(2.5)));
    }

    #[test]
    fn finds_a_byte_that_names_no_value() {
        let mut sample = pose();
        assert_eq!(first_invalid(&sample), None);
        sample.valid = Byte::from_raw(2);
        let invalid = first_invalid(&sample).unwrap();
        assert_eq!(
            (invalid.path.as_str(), invalid.value),
            ("valid", Value::from(2))
        );
        assert_eq!(sample.valid.get(), None);
        assert!(!sample.valid.value());
        assert_eq!(format!("{:?}", sample.valid), "bool(2)?");
    }
}
