// Construction of the eq. (1) decoder: fixes the tree's shape (which slots and branches
// are present) once, so decode() only follows precomputed flags. Tables and operators
// validated themselves when they were built.
#include "volume/cascaded_decoder.h"

#include <stdexcept>
#include <utility>

namespace mfrt::volume {

CascadedDecoder::CascadedDecoder(Tables tables, RgbaOperator op32, RgbaOperator op10,
                                 RgbaOperator opTop)
    : m_tables(std::move(tables)), m_op32(op32), m_op10(op10), m_opTop(opTop) {
  for (std::size_t i = 0; i < kSlotCount; ++i) m_has[i] = m_tables[i].has_value();
  m_hasLeft = m_has[3] || m_has[2];
  m_hasRight = m_has[1] || m_has[0];
  if (!m_hasLeft && !m_hasRight) {
    throw std::invalid_argument(
        "CascadedDecoder: no lookup table given; at least one of L0..L3 is required");
  }
}

int CascadedDecoder::fieldCount() const {
  int n = 0;
  for (bool h : m_has) n += h ? 1 : 0;
  return n;
}

}  // namespace mfrt::volume
