//! FMU states: get, set, free, serialize, deserialize (FMI 3.0 §2.2.6.4-2.2.6.5).

use super::*;

/// `fmi3GetFMUState`: a new state when `*state` is NULL, else overwrites that state.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `state` is NULL
/// or points to a readable and writable `fmi3FMUState`.
pub unsafe fn get_fmu_state<M: Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    with3(c, "fmi3GetFMUState", |comp| {
        // SAFETY: the live inner component and the importer's pointer.
        let st = unsafe { f2::get_fmu_state::<M>(comp.inner, state.cast::<fmi2FMUstate>()) };
        if st < fmi3Error {
            // SAFETY: the call succeeded, so `state` is not NULL and holds the handle.
            let h = unsafe { *state };
            comp.state_times.retain(|(s, _)| *s != h);
            comp.state_times.push((h, comp.time));
        }
        st
    })
}

/// `fmi3SetFMUState`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile.
pub unsafe fn set_fmu_state<M: Model>(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    with3(c, "fmi3SetFMUState", |comp| {
        // SAFETY: the live inner component; the handle is only compared with live ones.
        let st = unsafe { f2::set_fmu_state::<M>(comp.inner, state) };
        if st < fmi3Error {
            if let Some((_, t)) = comp.state_times.iter().find(|(s, _)| *s == state) {
                comp.time = *t;
            }
        }
        st
    })
}

/// `fmi3FreeFMUState`: frees `*state` and sets it to NULL; NULL is accepted.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `state` is NULL
/// or points to a readable and writable `fmi3FMUState`.
pub unsafe fn free_fmu_state<M: Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    with3(c, "fmi3FreeFMUState", |comp| {
        let h = if state.is_null() {
            std::ptr::null_mut()
        } else {
            // SAFETY: `state` is not NULL (checked above) and readable (contract).
            unsafe { *state }
        };
        // SAFETY: the live inner component and the importer's pointer.
        let st = unsafe { f2::free_fmu_state::<M>(comp.inner, state.cast::<fmi2FMUstate>()) };
        if st < fmi3Error {
            comp.state_times.retain(|(s, _)| *s != h);
        }
        st
    })
}

/// The bytes this layer puts in front of the inner component's serialized state: a tag
/// and the instance's time.
pub(super) const TIME_HEADER: usize = 16;
pub(super) const TIME_TAG: &[u8; 8] = b"FMI3TIME";

/// `fmi3SerializedFMUStateSize`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `size` is NULL
/// or points to a writable `size_t`.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    with3(c, "fmi3SerializedFMUStateSize", |comp| {
        // SAFETY: the live inner component and the importer's pointer.
        let st = unsafe { f2::serialized_fmu_state_size::<M>(comp.inner, state, size) };
        if st < fmi3Error {
            // SAFETY: the call succeeded, so `size` is not NULL and was written.
            unsafe { *size += TIME_HEADER };
        }
        st
    })
}

/// `fmi3SerializeFMUState`: the time of the state, then the inner component's bytes.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `buf` is NULL or
/// has room for `size` bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    buf: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    const F: &str = "fmi3SerializeFMUState";
    with3(c, F, |comp| {
        if size < TIME_HEADER || buf.is_null() {
            return comp.error(
                F,
                format!("serializedState is NULL or its {size} bytes are too few"),
            );
        }
        // SAFETY: `buf` has room for `size >= TIME_HEADER` bytes (this function's contract).
        let rest = unsafe { buf.add(TIME_HEADER) };
        // SAFETY: the live inner component; `rest` has room for `size - TIME_HEADER` bytes.
        let st = unsafe { f2::serialize_fmu_state::<M>(comp.inner, state, rest.cast(), size - TIME_HEADER) };
        if st < fmi3Error {
            let t = comp
                .state_times
                .iter()
                .find(|(s, _)| *s == state)
                .map_or(comp.time, |(_, t)| *t);
            // SAFETY: `buf` has room for at least TIME_HEADER bytes (checked above).
            let Some(head) = (unsafe { slice_mut(buf, TIME_HEADER) }) else {
                return comp.error(F, "serializedState is NULL");
            };
            head[..8].copy_from_slice(TIME_TAG);
            head[8..].copy_from_slice(&t.to_le_bytes());
        }
        st
    })
}

/// `fmi3DeserializeFMUState`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `buf` is NULL or
/// holds `size` bytes, and `state` is NULL or points to a readable and writable
/// `fmi3FMUState`.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi3Instance,
    buf: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    const F: &str = "fmi3DeserializeFMUState";
    with3(c, F, |comp| {
        // SAFETY: `buf` holds `size` bytes (this function's contract); NULL gives None.
        let Some(bytes) = (unsafe { slice(buf, size) }) else {
            return comp.error(F, "serializedState is NULL");
        };
        if bytes.len() < TIME_HEADER || &bytes[..8] != TIME_TAG {
            return comp.error(F, "the buffer is not a serialised FMI 3.0 state of this FMU");
        }
        let mut t = [0u8; 8];
        t.copy_from_slice(&bytes[8..TIME_HEADER]);
        let t = f64::from_le_bytes(t);
        let body = &bytes[TIME_HEADER..];
        // SAFETY: the live inner component; `body` holds `body.len()` bytes and `state` is
        // the importer's pointer.
        let st = unsafe {
            f2::deserialize_fmu_state::<M>(comp.inner, body.as_ptr().cast(), body.len(), state.cast())
        };
        if st < fmi3Error {
            // SAFETY: the call succeeded, so `state` is not NULL and holds the handle.
            let h = unsafe { *state };
            comp.state_times.retain(|(s, _)| *s != h);
            comp.state_times.push((h, t));
        }
        st
    })
}
