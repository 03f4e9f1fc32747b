//! `fmi2Get*` and `fmi2Set*`: one generic function each, over the four FMI value types.
//! What differs between the types (the C element type, the accepted variable kinds, the
//! conversion) is an [`FmiType`] implementation.

use super::args::{null_args, slice_arg, slice_mut_arg};
use super::guard::guarded;
use crate::instance::{kind, mask, Instance, Value};
use crate::model::{Model, ModelError};
use crate::variables::Variable;
use fmi2_sys::{fmi2Component, fmi2Status, fmi2ValueReference};
use std::borrow::Cow;
use std::cell::RefCell;
use std::ffi::{c_int, CString};

/// One FMI value type (Real, Integer, Boolean, String).
pub trait FmiType {
    /// The element of the importer's value array.
    type C: Copy;
    /// What a set hands the layer per value (the C value itself, or an owned string).
    type Staged: Clone;
    const GET: &'static str;
    const SET: &'static str;
    /// The variable kinds this type reads ([`kind`] bits).
    const KINDS: u8;
    /// Whether a get keeps its results alive in the instance (strings).
    const KEEPS_RESULTS: bool = false;

    /// Reads one variable through its declared row; a string is kept alive in `keep`.
    fn read<M: Model>(
        inst: &Instance<M>,
        row: &Variable<M>,
        keep: &RefCell<Vec<CString>>,
    ) -> Result<Self::C, ModelError>;

    /// The importer's values as the layer checks and sets them.
    ///
    /// # Safety
    /// Every value is valid for its type (a string is NUL-terminated or null).
    unsafe fn stage(values: &[Self::C]) -> Cow<'_, [Self::Staged]>;

    fn value(x: &Self::Staged) -> Value<'_>;
}

pub(crate) enum Real {}
pub(crate) enum Integer {}
pub(crate) enum Boolean {}
pub(crate) enum Str {}

/// The numeric types, each named by its calls: the importer's values are set as they
/// are. FMI 2.0's and FMI 3.0's (`fmi3-export`) differ in the C element, the kinds and
/// the names.
#[doc(hidden)]
#[macro_export]
macro_rules! __numeric_types {
    ($($ty:ident: $c:ty, $get:literal, $set:literal, $kinds:expr,
        read($inst:ident, $row:ident) $read:expr, value($x:ident) $value:expr;)*) => {
        $(
            impl $crate::core::FmiType for $ty {
                type C = $c;
                type Staged = $c;
                const GET: &'static str = $get;
                const SET: &'static str = $set;
                const KINDS: u8 = $kinds;
                fn read<M: $crate::Model>(
                    $inst: &$crate::core::Instance<M>,
                    $row: &$crate::Variable<M>,
                    _: &::std::cell::RefCell<Vec<::std::ffi::CString>>,
                ) -> Result<$c, $crate::ModelError> {
                    $read
                }
                unsafe fn stage(values: &[$c]) -> ::std::borrow::Cow<'_, [$c]> {
                    ::std::borrow::Cow::Borrowed(values)
                }
                fn value($x: &$c) -> $crate::core::Value<'_> {
                    $value
                }
            }
        )*
    };
}

crate::__numeric_types! {
    Real: f64, "fmi2GetReal", "fmi2SetReal", kind::REAL,
        read(inst, row) inst.read_real(row), value(x) Value::Real(*x);
    Integer: c_int, "fmi2GetInteger", "fmi2SetInteger", kind::INTEGER | kind::ENUMERATION,
        read(inst, row) inst.read_integer(row), value(x) Value::Integer(*x);
    Boolean: c_int, "fmi2GetBoolean", "fmi2SetBoolean", kind::BOOLEAN,
        read(inst, row) inst.read_boolean(row).map(c_int::from),
        value(x) Value::Boolean(*x != 0);
}

/// A string type named by its calls: the strings a get returns stay valid until the
/// next get of strings. FMI 2.0's and FMI 3.0's (`fmi3-export`) are the same but for the
/// names.
#[doc(hidden)]
#[macro_export]
macro_rules! __string_type {
    ($ty:ident, $get:literal, $set:literal) => {
        impl $crate::core::FmiType for $ty {
            type C = *const ::std::ffi::c_char;
            type Staged = String;
            const GET: &'static str = $get;
            const SET: &'static str = $set;
            const KINDS: u8 = $crate::core::kind::STRING;
            const KEEPS_RESULTS: bool = true;
            fn read<M: $crate::Model>(
                inst: &$crate::core::Instance<M>,
                row: &$crate::Variable<M>,
                keep: &::std::cell::RefCell<Vec<::std::ffi::CString>>,
            ) -> Result<*const ::std::ffi::c_char, $crate::ModelError> {
                let s = $crate::core::c_string(&inst.read_string(row)?);
                // The bytes stay where they are when the CString moves into the instance.
                let p = s.as_ptr();
                keep.borrow_mut().push(s);
                Ok(p)
            }
            unsafe fn stage(
                values: &[*const ::std::ffi::c_char],
            ) -> ::std::borrow::Cow<'_, [String]> {
                values
                    .iter()
                    // SAFETY: NUL-terminated strings or null, per the contract.
                    .map(|p| {
                        unsafe { $crate::core::str_arg(*p) }
                            .map(::std::borrow::Cow::into_owned)
                            .unwrap_or_default()
                    })
                    .collect()
            }
            fn value(x: &String) -> $crate::core::Value<'_> {
                $crate::core::Value::String(x)
            }
        }
    };
}

crate::__string_type!(Str, "fmi2GetString", "fmi2SetString");

/// fmi2GetReal / fmi2GetInteger / fmi2GetBoolean / fmi2GetString.
///
/// # Safety
/// As for `guarded`; `vr` and `value` are null or point to `n` elements.
pub unsafe fn get<M: Model, T: FmiType>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut T::C,
) -> fmi2Status {
    // SAFETY: forwarded contract; slices per the FMI calling convention.
    unsafe {
        guarded::<M>(c, T::GET, mask::GET, |inst| {
            let (Some(vr), Some(out)) = (slice_arg(vr, n), slice_mut_arg(value, n)) else {
                return Err(null_args(T::GET));
            };
            let keep = RefCell::new(Vec::new());
            let result = inst.get(vr, out, T::KINDS, T::GET, |i, row| T::read(i, row, &keep));
            if T::KEEPS_RESULTS {
                // Also after a failure, so no pointer written to `value` dangles.
                inst.string_buffer = keep.into_inner();
            }
            result
        })
    }
}

/// fmi2SetReal / fmi2SetInteger / fmi2SetBoolean / fmi2SetString.
///
/// # Safety
/// As for `guarded`; `vr` and `value` are null or point to `n` elements.
pub unsafe fn set<M: Model, T: FmiType>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const T::C,
) -> fmi2Status {
    // SAFETY: forwarded contract; slices per the FMI calling convention.
    unsafe {
        guarded::<M>(c, T::SET, mask::SET, |inst| {
            let (Some(vr), Some(v)) = (slice_arg(vr, n), slice_arg(value, n)) else {
                return Err(null_args(T::SET));
            };
            let staged = T::stage(v);
            inst.set(vr, &staged[..], T::SET, T::value)
        })
    }
}
