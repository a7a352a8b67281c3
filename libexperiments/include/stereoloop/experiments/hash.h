// 64-bit FNV-1a, the one non-cryptographic hash of the CLI: fingerprints of runs and of image
// content (checkpoint journals), compare's job ids and matrix hash.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace stereoloop::experiments {

// The FNV-1a offset basis.
inline constexpr std::uint64_t kFnv1aOffset = 14695981039346656037ull;

// The hash of `size` bytes continuing from `hash` (start with kFnv1aOffset).
std::uint64_t Fnv1a(const void* bytes, std::size_t size, std::uint64_t hash = kFnv1aOffset);
// 16 lower-case hex digits.
std::string Hex64(std::uint64_t value);

}  // namespace stereoloop::experiments
