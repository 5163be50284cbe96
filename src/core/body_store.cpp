#include "dem/core/body_store.hpp"

namespace dem {

void BodyStore::compact_owned(const std::vector<char>& keep) {
  std::size_t out = 0;
  for (std::size_t i = 0; i < n_owned; ++i) {
    if (!keep[i]) continue;
    if (out != i) {
      for_each_field([&](const char*, auto& vec, unsigned) { vec[out] = vec[i]; });
    }
    ++out;
  }
  n_owned = out;
  resize(out);
}

void BodyStore::permute_owned(const std::vector<std::size_t>& order) {
  for_each_field([&](const char*, auto& vec, unsigned) {
    using V = std::decay_t<decltype(vec)>;
    V tmp(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) tmp[k] = vec[order[k]];
    vec.swap(tmp);
  });
}

std::size_t BodyStore::bytes() {
  std::size_t b = 0;
  for_each_field([&](const char*, auto& vec, unsigned) {
    b += vec.capacity() * sizeof(typename std::decay_t<decltype(vec)>::value_type);
  });
  return b;
}

}  // namespace dem
