#pragma once
// The seal every HDF5 file thixodem writes carries (docs/RELIABILITY.md, "Sealed files"): the
// file's first 512 bytes are an HDF5 user block (HDF5 and every tool built on it skip it, so
// h5dump, h5py and ParaView open the file as before) holding a short text with the SHA-256 of
// everything after the block and the file's size. A file thixodem reads back (a checkpoint, a
// settled sample in the cache, the outputs a restart continues) is checked against its seal
// before the HDF5 library sees a byte of it: a file that was cut short, appended to or damaged
// anywhere is refused by this check, never decoded by libhdf5, whose decoders of damaged
// metadata can read past their buffers (heap overflows and faults inside the library that no
// caller can prevent).
//
//   bytes 0..511   "thixodem sealed HDF5 file\n"
//                  "sha256 <64 lower-case hex digits of SHA-256 over bytes 512..end>\n"
//                  "bytes <the file's size in bytes, decimal>\n"
//                  then NUL bytes up to 512
//   bytes 512..    the HDF5 file (its superblock at 512: HDF5 finds it there by its own search)
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace thixodem::io {

// The HDF5 user block that holds the seal (HDF5 wants a power of two of at least 512).
inline constexpr std::size_t seal_block_bytes = 512;

// Writes the seal of `image` (a whole file whose first seal_block_bytes are its HDF5 user block)
// into that block. Throws std::logic_error when the image is not longer than the block.
void seal_image(std::vector<char>& image);

// Why `bytes` (a whole file) does not pass its seal, or nullopt when it does.
std::optional<std::string> seal_problem(const void* bytes, std::size_t size);

// The bytes of `file` when they pass their seal; otherwise throws io::InputError naming the file,
// `key` as the input at fault, and what is wrong (missing, unreadable, unsealed, cut short,
// damaged). `max_bytes` refuses larger files before they are read.
std::vector<char> read_sealed_file(const std::filesystem::path& file, const std::string& key,
                                   std::size_t max_bytes = std::size_t{1} << 34);

// The same check without keeping the bytes (read and hashed in blocks of 1 MiB): for files that
// HDF5 then opens by their path (a run's outputs, which a restart continues).
void check_sealed_file(const std::filesystem::path& file, const std::string& key);

}  // namespace thixodem::io
