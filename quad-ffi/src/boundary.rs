//! The C boundary, in one place (rustls-ffi's `panic.rs`/`ffi.rs` pattern): the panic boundary
//! and the NULL checks as macros, the allocation of the handle, and the no_std panic handler.
//!
//! Two builds, one behaviour:
//! - `std` (desktop): [`ffi_boundary!`] runs the body under `catch_unwind`, so a panic (a bug in
//!   quad) becomes a documented value instead of unwinding into C.
//! - no_std (firmware): the body runs as it is; the panic handler below calls a symbol that
//!   nothing defines, so a panic the optimiser cannot remove fails the link of the C program.
//!   The firmware therefore cannot panic, and needs no boundary.

/// Runs `$body` (a block; `return` inside it ends the body with that value, as the body runs
/// as a closure in both builds) behind the panic boundary. In the std build a caught panic yields
/// `$on_panic` (default `QUAD_STATUS_INTERNAL`); the no_std build cannot panic.
macro_rules! ffi_boundary {
    (on_panic: $on_panic:expr, $body:block) => {{
        #[cfg(feature = "std")]
        {
            match ::std::panic::catch_unwind(::core::panic::AssertUnwindSafe(|| $body)) {
                Ok(value) => value,
                Err(payload) => {
                    $crate::boundary::forget_payload(payload);
                    $on_panic
                }
            }
        }
        #[cfg(not(feature = "std"))]
        {
            (|| $body)()
        }
    }};
    ($body:block) => {
        ffi_boundary!(on_panic: $crate::status::QuadStatus::Internal, $body)
    };
}

/// `&T` from a caller's `*const T`, or `return QUAD_STATUS_NULL_POINTER` (from the enclosing
/// function or [`ffi_boundary!`] body). The caller's `# Safety` contract: NULL or a pointer to
/// a readable, aligned `T`.
macro_rules! try_ref {
    ($ptr:expr) => {
        // SAFETY: the exported function's contract: NULL (checked here) or readable and aligned.
        match unsafe { $ptr.as_ref() } {
            Some(r) => r,
            None => return $crate::status::QuadStatus::NullPointer,
        }
    };
}

/// `&mut T` from a caller's `*mut T`, or `return QUAD_STATUS_NULL_POINTER`. The caller's
/// `# Safety` contract: NULL or a pointer to a live, aligned `T` that no one else uses during
/// the call.
macro_rules! try_mut {
    ($ptr:expr) => {
        // SAFETY: the exported function's contract: NULL (checked here) or live, aligned and
        // exclusively ours for the call.
        match unsafe { $ptr.as_mut() } {
            Some(r) => r,
            None => return $crate::status::QuadStatus::NullPointer,
        }
    };
}

/// Disposes of a caught panic's payload without running its destructor: a destructor that
/// panicked in turn would unwind into C. Leaks the payload, once per caught panic (a bug in
/// quad, which the firmware build proves unreachable at link time).
#[cfg(feature = "std")]
#[cold]
pub(crate) fn forget_payload(payload: std::boxed::Box<dyn core::any::Any + Send>) {
    core::mem::forget(payload);
}

/// One block for `layout` from the Rust global allocator (the system's `malloc` unless the
/// program chose another), or NULL.
///
/// # Safety
/// `layout` has a non-zero size.
#[cfg(feature = "std")]
pub(crate) unsafe fn allocate(layout: core::alloc::Layout) -> *mut u8 {
    // SAFETY: non-zero size by the caller's guarantee.
    unsafe { std::alloc::alloc(layout) }
}

/// Returns a block of [`allocate`] with the same `layout`.
///
/// # Safety
/// `p` came from [`allocate`] with `layout` and is released once.
#[cfg(feature = "std")]
pub(crate) unsafe fn release(p: *mut u8, layout: core::alloc::Layout) {
    // SAFETY: forwarded contract.
    unsafe { std::alloc::dealloc(p, layout) }
}

#[cfg(not(feature = "std"))]
unsafe extern "C" {
    // The C library's allocator: the only libc functions the firmware build calls besides the
    // mem* functions the compiler emits (.ci/ffi.sh checks the library's undefined symbols).
    fn malloc(size: usize) -> *mut core::ffi::c_void;
    fn free(p: *mut core::ffi::c_void);
}

/// One block for `layout` from the C library's `malloc`, or NULL. `malloc` aligns for every
/// fundamental type (8 bytes on 32-bit ARM, 16 on x86-64); the handle needs no more
/// (`controller.rs` asserts it at compile time).
///
/// # Safety
/// `layout` has a non-zero size.
#[cfg(not(feature = "std"))]
pub(crate) unsafe fn allocate(layout: core::alloc::Layout) -> *mut u8 {
    // SAFETY: plain C call; a non-zero size.
    unsafe { malloc(layout.size()) }.cast()
}

/// Returns a block of [`allocate`] to `free`.
///
/// # Safety
/// `p` came from [`allocate`] and is released once.
#[cfg(not(feature = "std"))]
pub(crate) unsafe fn release(p: *mut u8, _layout: core::alloc::Layout) {
    // SAFETY: `p` came from malloc, by the caller's guarantee.
    unsafe { free(p.cast()) }
}

/// The firmware build's panic handler: the proof that the firmware cannot panic.
///
/// It calls `quad_ffi_panic_is_reachable`, which no library defines. With fat LTO the handler
/// is only kept if some exported function can reach a panic (an index, an `unwrap`, an
/// arithmetic overflow check, `f32::clamp`'s assertion): then `libquad_ffi.a` has that
/// undefined symbol, the symbol check of `.ci/ffi.sh` names it, and linking the C program fails
/// with "undefined reference to `quad_ffi_panic_is_reachable`".
#[cfg(not(feature = "std"))]
#[panic_handler]
fn panic_is_reachable(_: &core::panic::PanicInfo<'_>) -> ! {
    unsafe extern "C" {
        /// Deliberately defined nowhere (see above).
        fn quad_ffi_panic_is_reachable() -> !;
    }
    // SAFETY: never runs: a program that could call it does not link.
    unsafe { quad_ffi_panic_is_reachable() }
}

/// The float minimum and maximum that LLVM calls on a target without a floating-point unit (or
/// where it does not inline them) for `f32::min` and `f32::max`: C99's `fminf`/`fmaxf` (stable
/// rustc) or C23's `fminimum_numf`/`fmaximum_numf` (newer LLVM). They belong to libm, and the
/// drone's 2011 glibc has no C23 functions at all, so the firmware build defines them itself
/// (IEEE 754-2019 minimumNumber/maximumNumber: a NaN operand is ignored, -0 < +0, which is
/// also a valid `fminf`/`fmaxf`). Plain compares and selects: nothing LLVM would turn back into
/// the same call.
#[cfg(not(feature = "std"))]
mod float_helpers {
    fn min_num(a: f32, b: f32) -> f32 {
        if a.is_nan() || b < a || (b == a && b.is_sign_negative()) {
            b
        } else {
            a
        }
    }

    fn max_num(a: f32, b: f32) -> f32 {
        if a.is_nan() || b > a || (b == a && b.is_sign_positive()) {
            b
        } else {
            a
        }
    }

    #[unsafe(no_mangle)]
    extern "C" fn fminimum_numf(a: f32, b: f32) -> f32 {
        min_num(a, b)
    }

    #[unsafe(no_mangle)]
    extern "C" fn fmaximum_numf(a: f32, b: f32) -> f32 {
        max_num(a, b)
    }

    #[unsafe(no_mangle)]
    extern "C" fn fminf(a: f32, b: f32) -> f32 {
        min_num(a, b)
    }

    #[unsafe(no_mangle)]
    extern "C" fn fmaxf(a: f32, b: f32) -> f32 {
        max_num(a, b)
    }
}
