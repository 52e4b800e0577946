#pragma once
// Little helpers for the checkpoint format: fixed-width values, length-prefixed arrays.
#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/core/types.hpp"

namespace eqd::binary {

template <typename T>
void put(std::ostream& out, const T& value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

template <typename T>
T get(std::istream& in) {
  T value{};
  if (!in.read(reinterpret_cast<char*>(&value), sizeof(T))) throw std::runtime_error("checkpoint is truncated");
  return value;
}

inline void put_string(std::ostream& out, const std::string& s) {
  put<std::uint64_t>(out, s.size());
  out.write(s.data(), static_cast<std::streamsize>(s.size()));
}

inline std::string get_string(std::istream& in, std::uint64_t limit = 1ULL << 30) {
  const auto n = get<std::uint64_t>(in);
  if (n > limit) throw std::runtime_error("checkpoint is damaged (string length " + std::to_string(n) + ")");
  std::string s(n, '\0');
  if (!in.read(s.data(), static_cast<std::streamsize>(n))) throw std::runtime_error("checkpoint is truncated");
  return s;
}

inline void put_doubles(std::ostream& out, const double* data, std::size_t n) {
  put<std::uint64_t>(out, n);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n * sizeof(double)));
}

inline std::vector<double> get_doubles(std::istream& in, std::uint64_t limit = 1ULL << 32) {
  const auto n = get<std::uint64_t>(in);
  if (n > limit) throw std::runtime_error("checkpoint is damaged (array length " + std::to_string(n) + ")");
  std::vector<double> v(n);
  if (!in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(double))))
    throw std::runtime_error("checkpoint is truncated");
  return v;
}

inline void put_vector(std::ostream& out, const Vector& v) {
  put_doubles(out, v.data(), static_cast<std::size_t>(v.size()));
}

inline Vector get_vector(std::istream& in) {
  const std::vector<double> d = get_doubles(in, 1ULL << 28);
  return Eigen::Map<const Vector>(d.data(), static_cast<Eigen::Index>(d.size()));
}

}  // namespace eqd::binary
