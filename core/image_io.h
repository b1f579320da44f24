// When the image I/O module is loaded (core/image_io_impl.h says why it is loaded lazily).
// image_writer.h's functions load it on first use; a program that knows it will write an image
// (the `mfrt render` command) starts loading it early, in the background,
// so the load overlaps reading the scene instead of following it.
#pragma once

namespace mfrt::core {

/// Starts loading the image I/O module on a background thread; returns at once. Idempotent,
/// thread-safe. A failure is not reported here but by the first image function called.
void preloadImageIo();

/// Whether the module is loaded (for tests and diagnostics); does not load it.
bool imageIoLoaded();

}  // namespace mfrt::core
