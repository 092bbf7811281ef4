//! Caller memory seen as Rust values: every raw pointer the C functions take is checked
//! here (NULL, alignment, length, tag) before it becomes a reference. All of the crate's
//! `unsafe` is in this file.

use core::mem::{align_of, offset_of, size_of, MaybeUninit};
use core::ptr::{addr_of, addr_of_mut};

use svin_core::{Cell, Model};

use crate::status::SvinStatus;
use crate::types::SvinCell;

/// Alignment, in bytes, that every model storage and workspace buffer must have.
pub const SVIN_ALIGN: usize = 8;

/// Bytes of `svin_model` storage: an upper bound of the parsed model on every supported
/// target (2 456 B on 64-bit hosts, less on 32-bit), plus its tag, with room to spare.
pub const SVIN_MODEL_SIZE: usize = 2560;

/// `SVIN_MODEL_SIZE` in 8-byte words.
pub const SVIN_MODEL_WORDS: usize = SVIN_MODEL_SIZE / 8;

/// Caller-owned storage for one parsed model (`SVIN_MODEL_SIZE` bytes, 8-byte aligned).
/// Its contents are private: fill it with `svin_model_parse`. It keeps pointing into the
/// model file bytes given to the parse, so those bytes must stay valid and unchanged for as
/// long as the model is used. It may be copied (`memcpy`) like plain data.
#[repr(C)]
pub struct SvinModel {
    /// Opaque.
    pub opaque: [u64; SVIN_MODEL_WORDS],
}

/// Tag of a parsed model ("SvMd" in memory).
const MODEL_TAG: u32 = u32::from_le_bytes(*b"SvMd");

/// What `svin_model` storage holds: the tag, then the model once the tag is set.
#[repr(C)]
struct ModelSlot {
    tag: u32,
    model: MaybeUninit<Model<'static>>,
}

const _: () = assert!(size_of::<ModelSlot>() <= size_of::<SvinModel>());
const _: () = assert!(align_of::<ModelSlot>() <= SVIN_ALIGN);
const _: () = assert!(align_of::<SvinModel>() == SVIN_ALIGN);

/// NULL and alignment check of a model or workspace pointer.
fn check_handle<T>(p: *const T) -> Result<(), SvinStatus> {
    if p.is_null() {
        Err(SvinStatus::NullPointer)
    } else if !p.addr().is_multiple_of(SVIN_ALIGN) {
        Err(SvinStatus::Misaligned)
    } else {
        Ok(())
    }
}

/// A caller's `(pointer, length)` array as a slice.
///
/// # Safety
/// Unless NULL or misaligned (both refused), `p` must point to `len` initialised values of
/// `T` that nothing writes during the call (the documented C contract).
pub(crate) unsafe fn slice_in<'a, T>(p: *const T, len: usize) -> Result<&'a [T], SvinStatus> {
    check_array(p, len)?;
    // SAFETY: non-null and aligned (checked), total size <= isize::MAX (checked), and the
    // caller guarantees `len` readable, initialised `T`s not written during the call.
    Ok(unsafe { core::slice::from_raw_parts(p, len) })
}

/// A caller's `(pointer, length)` output array as a mutable slice.
///
/// # Safety
/// Unless NULL or misaligned (both refused), `p` must point to `len` writable values of `T`
/// that nothing else reads or writes during the call.
pub(crate) unsafe fn slice_out<'a, T>(p: *mut T, len: usize) -> Result<&'a mut [T], SvinStatus> {
    check_array(p, len)?;
    // SAFETY: as in `slice_in`, and the caller guarantees exclusive access for the call.
    // Every output type here (u8, f32, i32, Q16.16, SvinCell) is valid for any bit pattern.
    Ok(unsafe { core::slice::from_raw_parts_mut(p, len) })
}

/// NULL, alignment and total-size check of a caller's `(pointer, length)` array.
pub(crate) fn check_array<T>(p: *const T, len: usize) -> Result<(), SvinStatus> {
    if p.is_null() {
        return Err(SvinStatus::NullPointer);
    }
    if !p.addr().is_multiple_of(align_of::<T>()) {
        return Err(SvinStatus::Misaligned);
    }
    match len.checked_mul(size_of::<T>()) {
        Some(bytes) if bytes <= isize::MAX as usize => Ok(()),
        _ => Err(SvinStatus::BadLength),
    }
}

/// A caller's `svin_cell` output array as svin-core cells, which have the same layout
/// (asserted below), so that a path is copied out as it is.
///
/// # Safety
/// As [`slice_out`].
pub(crate) unsafe fn cells_out<'a>(
    p: *mut SvinCell,
    len: usize,
) -> Result<&'a mut [Cell], SvinStatus> {
    // SAFETY: forwarded contract; `Cell` and `SvinCell` have the same size, alignment and
    // field offsets (asserted), and both are valid for every bit pattern.
    unsafe { slice_out(p.cast::<Cell>(), len) }
}

const _: () = assert!(size_of::<Cell>() == size_of::<SvinCell>());
const _: () = assert!(align_of::<Cell>() == align_of::<SvinCell>());
const _: () = assert!(offset_of!(Cell, row) == offset_of!(SvinCell, row));
const _: () = assert!(offset_of!(Cell, col) == offset_of!(SvinCell, col));

/// Writes one result value through a caller's out-pointer; NULL is refused.
///
/// # Safety
/// Unless NULL or misaligned (both refused), `p` must be valid for one write of `T`.
pub(crate) unsafe fn write_out<T>(p: *mut T, value: T) -> Result<(), SvinStatus> {
    if p.is_null() {
        return Err(SvinStatus::NullPointer);
    }
    if !p.addr().is_multiple_of(align_of::<T>()) {
        return Err(SvinStatus::Misaligned);
    }
    // SAFETY: non-null, aligned, and the caller guarantees it is valid for a write; `write`
    // does not read or drop the old (possibly uninitialised) contents.
    unsafe { p.write(value) };
    Ok(())
}

/// Parses `bytes[..len]` into the caller's model storage. The tag is cleared first, so a
/// failed parse leaves storage that every other call refuses.
///
/// # Safety
/// Unless NULL or misaligned, `storage` must be valid for writes of `SVIN_MODEL_SIZE` bytes;
/// `bytes` must point to `len` readable bytes that stay valid and unchanged for as long as
/// the parsed model is used.
pub(crate) unsafe fn parse_into(
    storage: *mut SvinModel,
    bytes: *const u8,
    len: usize,
) -> Result<(), SvinStatus> {
    check_handle(storage)?;
    let slot = storage.cast::<ModelSlot>();
    // SAFETY: `slot` is non-null, aligned and inside the caller's storage (size asserted
    // above); writing the tag field needs no initialised contents.
    unsafe { addr_of_mut!((*slot).tag).write(0) };
    // SAFETY: the caller keeps the bytes valid and unchanged while the model is used, which
    // is what the 'static lifetime of the parsed model stands for.
    let file: &'static [u8] = unsafe { slice_in(bytes, len)? };
    let model = Model::parse(file)?;
    // SAFETY: as above; the old contents are overwritten without being read or dropped.
    unsafe {
        addr_of_mut!((*slot).model).write(MaybeUninit::new(model));
        addr_of_mut!((*slot).tag).write(MODEL_TAG);
    }
    Ok(())
}

/// The parsed model held by caller storage.
///
/// # Safety
/// Unless NULL or misaligned, `storage` must be valid for reads of `SVIN_MODEL_SIZE` bytes
/// (any contents), not written during the call; a parsed model's file bytes must still be
/// valid.
// Not inlined: one copy serves every C function (flash of the C layer).
#[inline(never)]
pub(crate) unsafe fn model_ref<'a>(storage: *const SvinModel) -> Result<&'a Model<'a>, SvinStatus> {
    check_handle(storage)?;
    let slot = storage.cast::<ModelSlot>();
    // SAFETY: non-null, aligned, readable (caller contract); the tag is a plain u32.
    let tag = unsafe { addr_of!((*slot).tag).read() };
    if tag != MODEL_TAG {
        return Err(SvinStatus::BadModel);
    }
    // SAFETY: only `parse_into` writes MODEL_TAG, right after writing a valid model.
    Ok(unsafe { (*slot).model.assume_init_ref() })
}

/// Checks a workspace buffer pointer and length against the `size` its kind's layout
/// needs.
pub(crate) fn check_buffer(buf: *const u8, len: usize, size: usize) -> Result<(), SvinStatus> {
    check_handle(buf)?;
    if len < size {
        return Err(SvinStatus::BufferTooSmall);
    }
    Ok(())
}

/// First 8 bytes of an initialised workspace buffer: the tag, then the workspace kind
/// (a `SvinWorkspaceKind` value, which `workspace.rs` maps to a type).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub(crate) struct WsHeader {
    tag: u32,
    kind: u32,
}

/// Tag of an initialised workspace ("SvWs" in memory).
const WS_TAG: u32 = u32::from_le_bytes(*b"SvWs");

impl WsHeader {
    /// The header of a workspace of `kind`.
    pub(crate) fn new(kind: u32) -> Self {
        Self { tag: WS_TAG, kind }
    }

    /// The kind this header names, `None` unless it carries the workspace tag.
    pub(crate) fn kind(self) -> Option<u32> {
        (self.tag == WS_TAG).then_some(self.kind)
    }
}

/// Writes a fresh workspace of type `T` (header then workspace) into a checked buffer.
///
/// # Safety
/// `buf` passed [`check_buffer`] for the size of `WsSlot<T>`, and is
/// valid for writes of that many bytes, not accessed by anything else during the call.
pub(crate) unsafe fn init_slot<T>(buf: *mut u8, header: WsHeader, ws: T) {
    let slot = buf.cast::<WsSlot<T>>();
    // SAFETY: aligned (SVIN_ALIGN >= align_of WsSlot, asserted in workspace.rs), large
    // enough (checked) and exclusively ours; old contents are neither read nor dropped.
    unsafe {
        addr_of_mut!((*slot).ws).write(ws);
        addr_of_mut!((*slot).header).write(header);
    }
}

/// The header of a workspace buffer.
///
/// # Safety
/// Unless NULL or misaligned, `buf` must be readable for at least the header's 8 bytes.
pub(crate) unsafe fn header(buf: *const u8) -> Result<WsHeader, SvinStatus> {
    check_handle(buf)?;
    // SAFETY: non-null, aligned, readable (caller contract); plain integers.
    Ok(unsafe { buf.cast::<WsHeader>().read() })
}

/// The workspace behind a buffer whose header the caller already checked to be of type `T`.
///
/// # Safety
/// `buf` passed [`header`] and its header says it holds a `WsSlot<T>` written by
/// [`init_slot`]; nothing else accesses the buffer during the returned borrow.
pub(crate) unsafe fn slot_mut<'a, T>(buf: *mut u8) -> &'a mut T {
    // SAFETY: see the function contract: initialised, aligned, exclusive.
    unsafe { &mut (*buf.cast::<WsSlot<T>>()).ws }
}

/// The workspace behind a buffer, shared.
///
/// # Safety
/// As [`slot_mut`], except that others may read (not write) the buffer meanwhile.
pub(crate) unsafe fn slot_ref<'a, T>(buf: *const u8) -> &'a T {
    // SAFETY: see the function contract.
    unsafe { &(*buf.cast::<WsSlot<T>>()).ws }
}

/// A workspace buffer's layout: the header, then the workspace.
#[repr(C)]
pub(crate) struct WsSlot<T> {
    header: WsHeader,
    ws: T,
}
