//! The FMI 3.0 value types over fmi2-export's generic get and set: what differs per
//! type is the C element, the variable kinds it serves and the names of its calls.

use fmi2_export::core::{kind, FmiType, Instance, Value};
use fmi2_export::variables::Variable;
use fmi2_export::{Model, ModelError};
use std::borrow::Cow;
use std::cell::RefCell;
use std::ffi::CString;

/// `fmi3GetFloat64` / `fmi3SetFloat64`.
#[derive(Debug)]
pub enum Float64 {}
/// `fmi3GetInt32` / `fmi3SetInt32`.
#[derive(Debug)]
pub enum Int32 {}
/// `fmi3GetInt64` / `fmi3SetInt64`: the enumerations.
#[derive(Debug)]
pub enum Int64 {}
/// `fmi3GetBoolean` / `fmi3SetBoolean`.
#[derive(Debug)]
pub enum Boolean {}

// The types that serve variables of this project's tables, as FMI 2.0's do.
fmi2_export::__numeric_types! {
    Float64: f64, "fmi3GetFloat64", "fmi3SetFloat64", kind::REAL,
        read(inst, row) inst.read_real(row), value(x) Value::Real(*x);
    Int32: i32, "fmi3GetInt32", "fmi3SetInt32", kind::INTEGER,
        read(inst, row) inst.read_integer(row), value(x) Value::Integer(*x);
    // Enumerations travel as Int64 in FMI 3.0; the set entry refuses values outside
    // i32 first (no item of a table here is), so the conversion below is exact.
    Int64: i64, "fmi3GetInt64", "fmi3SetInt64", kind::ENUMERATION,
        read(inst, row) inst.read_integer(row).map(i64::from),
        value(x) Value::Integer(*x as i32);
    Boolean: u8, "fmi3GetBoolean", "fmi3SetBoolean", kind::BOOLEAN,
        read(inst, row) inst.read_boolean(row).map(u8::from), value(x) Value::Boolean(*x != 0);
}

/// The types no variable of a table here has: every value reference is refused with the
/// call that serves it (an empty call succeeds, as the standard has it).
macro_rules! unserved {
    ($($ty:ident: $c:ty, $get:literal, $set:literal;)*) => {
        $(
            #[doc = concat!("`", $get, "` / `", $set, "`: no variable has this type.")]
            #[derive(Debug)]
            pub enum $ty {}
            impl FmiType for $ty {
                type C = $c;
                type Staged = $c;
                const GET: &'static str = $get;
                const SET: &'static str = $set;
                const KINDS: u8 = 0;
                fn read<M: Model>(
                    _: &Instance<M>,
                    row: &Variable<M>,
                    _: &RefCell<Vec<CString>>,
                ) -> Result<$c, ModelError> {
                    Err(ModelError::new(format!("{} is not of this type", row.sv.name)))
                }
                unsafe fn stage(values: &[$c]) -> Cow<'_, [$c]> {
                    Cow::Borrowed(values)
                }
                fn value(_: &$c) -> Value<'_> {
                    // Never reached: no variable has a kind in KINDS, so every set is
                    // refused by its type check before a value is looked at.
                    Value::Boolean(false)
                }
            }
        )*
    };
}

unserved! {
    Float32: f32, "fmi3GetFloat32", "fmi3SetFloat32";
    Int8: i8, "fmi3GetInt8", "fmi3SetInt8";
    UInt8: u8, "fmi3GetUInt8", "fmi3SetUInt8";
    Int16: i16, "fmi3GetInt16", "fmi3SetInt16";
    UInt16: u16, "fmi3GetUInt16", "fmi3SetUInt16";
    UInt32: u32, "fmi3GetUInt32", "fmi3SetUInt32";
    UInt64: u64, "fmi3GetUInt64", "fmi3SetUInt64";
    Binary: fmi3_sys::fmi3Binary, "fmi3GetBinary", "fmi3SetBinary";
    Clock: u8, "fmi3GetClock", "fmi3SetClock";
}

/// `fmi3GetString` / `fmi3SetString`.
#[derive(Debug)]
pub enum Str {}

fmi2_export::__string_type!(Str, "fmi3GetString", "fmi3SetString");
