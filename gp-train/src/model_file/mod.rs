//! The `.gpb` model file, written and opened: one description of what a model holds
//! ([`ModelContents`]), where its rows come from ([`RowSource`]), the [`writer`], [`convert`] (a
//! model's own contents and rows, to write it again in another precision or layout), and
//! [`open`] (a model file mapped and validated, lent to its caller).
//!
//! A fit describes its inputs and placement; `convert` and `bench`'s f16 twin describe an
//! existing model. The writer never looks further upstream than this description.

pub mod albedo;
pub mod attach;
pub mod contents;
pub mod convert;
pub mod open;
pub mod writer;

pub use contents::{Attachment, ModelContents, RowSource};
pub use writer::{model_bytes, write_model};
