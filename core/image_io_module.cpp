// The entry point of libmfrt_image_io (core/image_io_impl.h): the module is image_writer.cpp
// and this table, linked with -Bsymbolic so the table points at the module's own definitions,
// not at mfrt_core's forwarders of the same names (core/image_io.cpp).
#include "core/image_io_impl.h"

extern "C" __attribute__((visibility("default"))) const mfrt::core::detail::ImageIoTable* mfrt_image_io_table() {
  static const mfrt::core::detail::ImageIoTable table{mfrt::core::detail::ImageIoTable::kVersion,
                                                      &mfrt::core::writeImage, &mfrt::core::readImage};
  return &table;
}
