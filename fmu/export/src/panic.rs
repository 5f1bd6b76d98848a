//! Panics in the model are caught at the boundary and their message goes to the instance's logger,
//! never to the host's stderr.
//!
//! The FMU's binary links its own copy of the standard library, so the hook installed here is that
//! copy's: a Rust host's panics never reach it, nor does it replace the host's hook. While a
//! guarded call runs on a thread, the hook only keeps the panic's message and location for the
//! guard to log; a panic outside any guarded call (on a thread of the model's own, or, when the
//! layer is linked into a program rather than loaded as an FMU, the program's own panics) goes to
//! the hook that was installed before, as if this one did not exist.
//!
//! Soundness of the thread-locals: a panic runs the hook on the panicking thread and unwinds only
//! that thread's stack, so the message stored by the hook is read by the `catch_unwind` of the
//! same thread, the one that catches this panic; nothing is shared between threads, and the only
//! process-wide state is the hook itself, installed once.

use std::any::Any;
use std::cell::Cell;
use std::panic::{self, AssertUnwindSafe, PanicHookInfo};
use std::sync::{Once, OnceLock};

thread_local! {
    /// Depth of guarded calls running on this thread.
    static GUARDED: Cell<u32> = const { Cell::new(0) };
    /// Message and location of the last panic inside a guarded call of this thread.
    static MESSAGE: Cell<Option<String>> = const { Cell::new(None) };
}

static HOOK: Once = Once::new();

/// The hook installed before this one, for panics outside guarded calls. Kept in a static rather
/// than captured, so that the hook itself is zero-sized and installing it allocates nothing: the
/// FMU's copy of std never frees its hook, and a captured box would be lost at every unload.
static PREVIOUS: OnceLock<Hook> = OnceLock::new();

/// A panic hook, as `std::panic::take_hook` returns it.
type Hook = Box<dyn Fn(&PanicHookInfo<'_>) + Sync + Send + 'static>;

fn install() {
    // `set_hook` may not be called while this thread panics (a host freeing its instances while
    // it unwinds): the guard then still catches, with the payload's text only.
    if std::thread::panicking() {
        return;
    }
    HOOK.call_once(|| {
        let _ = PREVIOUS.set(panic::take_hook());
        panic::set_hook(Box::new(hook));
    });
}

fn hook(info: &PanicHookInfo<'_>) {
    let kept = GUARDED.try_with(Cell::get).is_ok_and(|depth| depth > 0)
        && MESSAGE.try_with(|m| m.set(Some(describe(info)))).is_ok();
    if !kept && let Some(previous) = PREVIOUS.get() {
        previous(info);
    }
}

fn describe(info: &PanicHookInfo<'_>) -> String {
    let text = info.payload_as_str().unwrap_or("unknown panic");
    match info.location() {
        Some(at) => format!("{text} (at {}:{}:{})", at.file(), at.line(), at.column()),
        None => text.to_owned(),
    }
}

/// The text a panic payload carries.
pub(crate) fn payload_text(payload: &(dyn Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("unknown panic")
}

/// Runs `f`; a panic in it is caught, with nothing printed, and returned as its message.
///
/// This runs around every call on an instance, so its path without a panic is one thread-local
/// access. The message is read only after a panic. The hook writes it at every panic inside a
/// guarded call, so what a panic that the model caught itself left there is overwritten by the
/// next one; a payload that arrives without the hook (`resume_unwind` of a new payload) is
/// recognised by its text and reported as it is.
#[inline(always)]
pub(crate) fn catch<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    if !HOOK.is_completed() {
        install();
    }
    let result = GUARDED.with(|depth| {
        depth.set(depth.get() + 1);
        let result = panic::catch_unwind(AssertUnwindSafe(f));
        depth.set(depth.get() - 1);
        result
    });
    result.map_err(|payload| {
        let text = payload_text(&*payload);
        match MESSAGE.with(Cell::take) {
            Some(message) if message.starts_with(text) => message,
            _ => text.to_owned(),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::catch;

    #[test]
    fn a_caught_panic_gives_its_message_and_location() {
        let message = catch(|| -> u8 { panic!("boom {}", 7) }).unwrap_err();
        assert!(message.starts_with("boom 7 (at "), "{message}");
        assert!(message.contains("panic.rs:"), "{message}");
        assert_eq!(catch(|| 5), Ok(5));
    }

    #[test]
    fn a_payload_resumed_without_the_hook_is_reported_by_its_own_text() {
        let message = catch(|| {
            let _ = std::panic::catch_unwind(|| panic!("caught inside"));
            std::panic::resume_unwind(Box::new("resumed"))
        })
        .unwrap_err();
        assert_eq!(message, "resumed");
    }

    #[test]
    fn a_panic_the_code_catches_itself_is_forgotten() {
        let inner = catch(|| std::panic::catch_unwind(|| panic!("inner")).is_err());
        assert_eq!(inner, Ok(true));
        // The next panic is reported with its own message, not the stale one.
        let message = catch(|| -> u8 { panic!("outer") }).unwrap_err();
        assert!(message.starts_with("outer"), "{message}");
    }
}
