//! The 34 `extern "C"` functions, generated from the signature table of
//! [`fmi2_sys::fmi2_functions!`]: each has its C name and signature from the table and
//! calls the entry point of the same field name in [`super::entry`].

/// The expansion of [`export_fmu!`](crate::export_fmu).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmu_impl {
    ($model:ty) => {
        $crate::sys::fmi2_functions!([$crate::__export_fmu_thunks] $model);
    };
}

/// One `#[no_mangle] extern "C"` function per entry of the signature table.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmu_thunks {
    ([$model:ty] $($field:ident $name:ident $ty:ident ($($arg:ident: $t:ty),*) $(-> $ret:ty)?;)*) => {
        $(
            #[doc = concat!("`", stringify!($name), "`, exported by `fmi2_export::export_fmu!`.")]
            ///
            /// # Safety
            /// The FMI 2.0 calling convention of this function.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name($($arg: $t),*) $(-> $ret)? {
                // SAFETY: the importer upholds the FMI 2.0 calling convention, which is
                // the entry point's contract.
                unsafe { $crate::ffi::entry::$field::<$model>($($arg),*) }
            }
        )*
    };
}
