//! Shared helpers of the C API: the registry of live instances, panics caught at the
//! boundary, C strings.

use std::any::TypeId;
use std::collections::BTreeMap;
use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;

/// Runs `f`, turning a panic into `Err` with its message.
pub(crate) fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
        if let Some(s) = p.downcast_ref::<&str>() {
            format!("internal error (panic): {s}")
        } else if let Some(s) = p.downcast_ref::<String>() {
            format!("internal error (panic): {s}")
        } else {
            "internal error (panic)".to_string()
        }
    })
}

/// A component behind an FMI instance pointer: recognisable, and able to log an error.
pub(crate) trait Component {
    /// the component's tag is intact (a foreign or freed pointer's is not)
    fn is_valid(&self) -> bool;
    /// reports an error through the importer's callback
    fn log_error(&self, msg: &str);
}

/// The addresses of the live instances of this library (FMI 2 and FMI 3). A pointer that is
/// not here (NULL, freed, foreign) is never dereferenced: every C entry point looks it up
/// first, so a second `FreeInstance` or a call after it is an error status, not a crash.
static LIVE: Mutex<BTreeMap<usize, TypeId>> = Mutex::new(BTreeMap::new());

fn live() -> std::sync::MutexGuard<'static, BTreeMap<usize, TypeId>> {
    // a panic while the lock was held cannot leave the set half-changed: recover it
    LIVE.lock().unwrap_or_else(|p| p.into_inner())
}

/// Boxes `c` and registers its address as a live instance of type `C`.
pub(crate) fn register<C: 'static>(c: C) -> *mut std::ffi::c_void {
    let p = Box::into_raw(Box::new(c));
    live().insert(p as usize, TypeId::of::<C>());
    p as *mut std::ffi::c_void
}

/// Whether `c` is a live instance of type `C` (an FMI 2 instance is not an FMI 3 one).
pub(crate) fn is_live<C: 'static>(c: *mut std::ffi::c_void) -> bool {
    !c.is_null() && live().get(&(c as usize)) == Some(&TypeId::of::<C>())
}

/// Runs `f` on the component behind `c`: NULL, a foreign or freed pointer, an error or a
/// panic give `error` (logged when the component is live).
pub(crate) fn with<C: Component + 'static>(
    c: *mut std::ffi::c_void,
    call: &str,
    error: std::ffi::c_int,
    f: impl FnOnce(&mut C) -> Result<std::ffi::c_int, crate::FmuError>,
) -> std::ffi::c_int {
    if !is_live::<C>(c) {
        return error;
    }
    let p = c as *mut C;
    if !unsafe { &*p }.is_valid() {
        return error;
    }
    match guarded(|| f(unsafe { &mut *p })) {
        Ok(Ok(s)) => s,
        Ok(Err(e)) => {
            unsafe { &*p }.log_error(&format!("{call}: {e}"));
            error
        }
        Err(panic) => {
            unsafe { &*p }.log_error(&format!("{call}: {panic}"));
            error
        }
    }
}

/// Frees the component behind `c` and unregisters it; NULL, foreign and already freed
/// pointers are ignored (never dereferenced), so a second free is a no-op.
pub(crate) fn free<C: Component + 'static>(c: *mut std::ffi::c_void, clear: impl FnOnce(&mut C)) {
    {
        let mut live = live();
        if c.is_null() || live.get(&(c as usize)) != Some(&TypeId::of::<C>()) {
            return;
        }
        live.remove(&(c as usize));
    }
    let p = c as *mut C;
    if !unsafe { &*p }.is_valid() {
        return;
    }
    clear(unsafe { &mut *p });
    let _ = guarded(|| drop(unsafe { Box::from_raw(p) }));
}

/// Gets `n` reals by value reference into `values`.
///
/// # Safety
/// `vr` and `values` point to `n` elements (checked for NULL).
pub(crate) unsafe fn get_reals(
    inst: &mut crate::Instance,
    vr: *const u32,
    n: usize,
    values: *mut f64,
) -> Result<(), crate::FmuError> {
    check_array(vr, n, "valueReferences")?;
    check_array(values, n, "values")?;
    for i in 0..n {
        let v = inst.get_real(unsafe { *vr.add(i) })?;
        unsafe { *values.add(i) = v };
    }
    Ok(())
}

/// Sets `n` reals by value reference from `values`.
///
/// # Safety
/// `vr` and `values` point to `n` elements (checked for NULL).
pub(crate) unsafe fn set_reals(
    inst: &mut crate::Instance,
    vr: *const u32,
    n: usize,
    values: *const f64,
) -> Result<(), crate::FmuError> {
    check_array(vr, n, "valueReferences")?;
    check_array(values, n, "values")?;
    for i in 0..n {
        inst.set_real(unsafe { *vr.add(i) }, unsafe { *values.add(i) })?;
    }
    Ok(())
}

/// An array argument that must not be NULL when it has elements.
pub(crate) fn check_array<T>(p: *const T, n: usize, what: &str) -> Result<(), crate::FmuError> {
    if n > 0 && p.is_null() { Err(crate::FmuError::Argument(format!("{what} is NULL"))) } else { Ok(()) }
}

/// A C string as Rust text (`None` for NULL).
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string.
pub(crate) unsafe fn text(p: *const c_char) -> Option<String> {
    if p.is_null() { None } else { Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()) }
}

/// The path of a `file:` URI (FMI 2 resource location), percent-decoded.
pub(crate) fn uri_to_path(uri: &str) -> std::path::PathBuf {
    let rest = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))
        .unwrap_or(uri);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%'
            && i + 2 < bytes.len()
            && let Some(b) = std::str::from_utf8(&bytes[i + 1..i + 3]).ok().and_then(|h| u8::from_str_radix(h, 16).ok())
        {
            out.push(b);
            i += 3;
            continue;
        }
        out.push(bytes[i]);
        i += 1;
    }
    std::path::PathBuf::from(String::from_utf8_lossy(&out).into_owned())
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_panic_becomes_an_error_with_its_message() {
        let r: Result<(), String> = super::guarded(|| panic!("index out of bounds"));
        assert!(r.unwrap_err().contains("index out of bounds"));
        let r = super::guarded(|| std::panic::panic_any(7u8));
        assert_eq!(r.unwrap_err(), "internal error (panic)");
        assert_eq!(super::guarded(|| 3), Ok(3));
    }

    #[test]
    fn file_uris_become_paths() {
        assert_eq!(super::uri_to_path("file:///tmp/a%20b/resources"), std::path::PathBuf::from("/tmp/a b/resources"));
        assert_eq!(super::uri_to_path("file:/tmp/x"), std::path::PathBuf::from("/tmp/x"));
        assert_eq!(super::uri_to_path("file://localhost/tmp/x"), std::path::PathBuf::from("/tmp/x"));
    }
}
