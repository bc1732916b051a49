#pragma once
// Plain binary records for checkpoints: a value as its bytes, a vector as its length and then
// its elements in one write. Reading checks the length against a bound before allocating and
// says which part was cut short.
#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace talus {

template <class T>
void write_value(std::ostream& out, const T& x) {
    static_assert(std::is_trivially_copyable_v<T>);
    out.write(reinterpret_cast<const char*>(&x), sizeof x);
}

template <class T>
void read_value(std::istream& in, T& x, const std::string& what) {
    static_assert(std::is_trivially_copyable_v<T>);
    in.read(reinterpret_cast<char*>(&x), sizeof x);
    if (!in) throw std::runtime_error(what + " is cut short");
}

template <class T>
void write_vector(std::ostream& out, const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    write_value(out, static_cast<std::uint64_t>(v.size()));
    out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}

template <class T>
void read_vector(std::istream& in, std::vector<T>& v, const std::string& what) {
    static_assert(std::is_trivially_copyable_v<T>);
    std::uint64_t n = 0;
    read_value(in, n, what);
    if (n > (1ULL << 40) / sizeof(T)) throw std::runtime_error(what + " is damaged (a list of " + std::to_string(n) + " entries)");
    v.resize(n);
    in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
    if (!in) throw std::runtime_error(what + " is cut short");
}

}  // namespace talus
