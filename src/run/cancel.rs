//! Stopping a case between two control steps: a study sets the flag of the cases a worker thread runs, and the
//! step loop ends its case with [`super::RunError::Cancelled`] at the next step once the flag is set (so a slow
//! Python law stops within one step of returning, not at the end of its case).

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

thread_local! {
    static FLAG: RefCell<Option<Arc<AtomicBool>>> = const { RefCell::new(None) };
}

/// Run `f` on this thread with `flag` as the cancellation flag of the cases it runs (restored afterwards).
pub fn with_flag<R>(flag: Option<Arc<AtomicBool>>, f: impl FnOnce() -> R) -> R {
    let previous = FLAG.with(|c| c.replace(flag));
    let result = f();
    FLAG.with(|c| *c.borrow_mut() = previous);
    result
}

/// The cancellation flag of this thread's cases, if any (to hand on to the threads a case fans out to).
pub fn current() -> Option<Arc<AtomicBool>> {
    FLAG.with(|c| c.borrow().clone())
}

/// Whether the study running this thread's case was asked to stop.
pub fn requested() -> bool {
    FLAG.with(|c| {
        c.borrow()
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    })
}
