#include "io/sealed_file.hpp"

#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string_view>

#include "io/input_error.hpp"

namespace thixodem::io {
namespace {

constexpr std::string_view kFirstLine = "thixodem sealed HDF5 file\n";
constexpr std::string_view kHdf5Signature = "\x89HDF\r\n\x1a\n";
constexpr std::size_t kDigestBytes = 32;

void sha256(const char* data, std::size_t size, unsigned char (&out)[kDigestBytes]) {
  unsigned int n = 0;
  if (EVP_Digest(data, size, out, &n, EVP_sha256(), nullptr) != 1 || n != kDigestBytes)
    throw std::runtime_error("SHA-256 (OpenSSL EVP_Digest) failed");
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// The text of the block for a file of `size` bytes whose payload has `digest`.
std::string seal_text(const unsigned char (&digest)[kDigestBytes], std::size_t size) {
  static constexpr char hex[] = "0123456789abcdef";
  std::string t(kFirstLine);
  t += "sha256 ";
  for (unsigned char b : digest) {
    t += hex[b >> 4];
    t += hex[b & 15];
  }
  t += "\nbytes " + std::to_string(size) + "\n";
  return t;
}

}  // namespace

void seal_image(std::vector<char>& image) {
  if (image.size() <= seal_block_bytes)
    throw std::logic_error("seal_image: an image of " + std::to_string(image.size()) + " bytes has no HDF5 file after its user block");
  unsigned char digest[kDigestBytes];
  sha256(image.data() + seal_block_bytes, image.size() - seal_block_bytes, digest);
  const std::string t = seal_text(digest, image.size());
  std::memset(image.data(), 0, seal_block_bytes);
  std::memcpy(image.data(), t.data(), t.size());
}

namespace {

struct ParsedSeal {
  unsigned char digest[kDigestBytes];
  std::optional<std::string> problem;
};

// Reads the seal in `head` (a file's first min(size, seal_block_bytes) bytes) of a file of
// `size` bytes: the stated digest, or why there is none that fits this file.
ParsedSeal parse_seal(std::string_view head, std::size_t size) {
  ParsedSeal s{};
  const auto fail = [&](std::string problem) {
    s.problem = std::move(problem);
    return s;
  };
  if (head.substr(0, kFirstLine.size()) != kFirstLine) {
    if (head.substr(0, kHdf5Signature.size()) == kHdf5Signature)
      return fail("an HDF5 file without thixodem's seal (written by a thixodem older than its sealed files, DEM "
                  "checkpoint format 4, or by another program): thixodem reads back only the files it sealed");
    return fail("not a file thixodem wrote: its first bytes are not thixodem's seal (damaged, or another file)");
  }
  if (size <= seal_block_bytes)
    return fail("the file holds " + std::to_string(size) + " bytes, not more than its " +
                std::to_string(seal_block_bytes) + "-byte seal: it was cut short");
  const auto damaged = [&](const std::string& what) { return fail("its seal is damaged (" + what + ")"); };
  std::size_t at = kFirstLine.size();
  if (head.substr(at, 7) != "sha256 ") return damaged("no sha256 line");
  at += 7;
  for (std::size_t k = 0; k < kDigestBytes; ++k, at += 2) {
    const int hi = hex_value(head[at]), lo = hex_value(head[at + 1]);  // within the 512 bytes
    if (hi < 0 || lo < 0) return damaged("the digest is not 64 lower-case hex digits");
    s.digest[k] = static_cast<unsigned char>(hi * 16 + lo);
  }
  if (head.substr(at, 7) != "\nbytes ") return damaged("no bytes line after the digest");
  at += 7;
  std::size_t stated_size = 0, digits = 0;
  for (; head[at] >= '0' && head[at] <= '9' && digits < 19; ++at, ++digits)
    stated_size = stated_size * 10 + static_cast<std::size_t>(head[at] - '0');
  if (digits == 0 || head[at] != '\n') return damaged("the size is not a decimal number");
  for (std::size_t k = at + 1; k < seal_block_bytes; ++k)
    if (head[k] != '\0') return damaged("bytes after its text are not zero");
  if (stated_size != size)
    return fail("the file holds " + std::to_string(size) + " bytes, its seal says " + std::to_string(stated_size) +
                ": it was cut short or appended to after it was written");
  return s;
}

// The verdict on a digest computed over the file against the one its seal states: a comparison
// of the whole digests at once (OpenSSL's, outside any instrumented code: a fuzzer learns
// nothing from which byte differs).
std::optional<std::string> compare_digests(const unsigned char (&actual)[kDigestBytes],
                                           const unsigned char (&stated)[kDigestBytes]) {
  if (CRYPTO_memcmp(actual, stated, kDigestBytes) != 0)
    return std::string("its contents do not match their SHA-256 in the seal: the file was damaged or changed after "
                       "thixodem wrote it");
  return std::nullopt;
}

}  // namespace

std::optional<std::string> seal_problem(const void* bytes, std::size_t size) {
  const char* p = static_cast<const char*>(bytes);
  const ParsedSeal seal = parse_seal(std::string_view(p, std::min(size, seal_block_bytes)), size);
  if (seal.problem) return seal.problem;
  unsigned char actual[kDigestBytes];
  sha256(p + seal_block_bytes, size - seal_block_bytes, actual);
  return compare_digests(actual, seal.digest);
}

namespace {

// The size of `file`, a regular file that exists (refuse(problem) names what is wrong otherwise).
template <class Refuse>
std::uintmax_t regular_file_size(const std::filesystem::path& file, const Refuse& refuse) {
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (ec || !std::filesystem::exists(status)) throw refuse("the file does not exist");
  if (!std::filesystem::is_regular_file(status)) throw refuse("not a regular file");
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (ec) throw refuse("its size cannot be read (" + ec.message() + ")");
  return size;
}

}  // namespace

std::vector<char> read_sealed_file(const std::filesystem::path& file, const std::string& key, std::size_t max_bytes) {
  const auto refuse = [&](const std::string& problem) { return InputError(file.string(), std::nullopt, key, problem); };
  const std::uintmax_t size = regular_file_size(file, refuse);
  if (size > max_bytes)
    throw refuse("the file holds " + std::to_string(size) + " bytes, more than the " + std::to_string(max_bytes) +
                 " a file of thixodem's can hold here");
  std::vector<char> bytes(static_cast<std::size_t>(size));
  std::ifstream in(file, std::ios::binary);
  if (!in || !in.read(bytes.data(), static_cast<std::streamsize>(bytes.size())) ||
      in.peek() != std::ifstream::traits_type::eof())
    throw refuse(std::string("cannot be read whole (") + std::strerror(errno) + ")");
  if (const auto problem = seal_problem(bytes.data(), bytes.size())) throw refuse(*problem);
  return bytes;
}

void check_sealed_file(const std::filesystem::path& file, const std::string& key) {
  const auto refuse = [&](const std::string& problem) { return InputError(file.string(), std::nullopt, key, problem); };
  const std::uintmax_t size = regular_file_size(file, refuse);
  std::ifstream in(file, std::ios::binary);
  std::vector<char> buffer(std::size_t{1} << 20);
  const std::size_t head_bytes = static_cast<std::size_t>(std::min<std::uintmax_t>(size, seal_block_bytes));
  if (!in || !in.read(buffer.data(), static_cast<std::streamsize>(head_bytes)))
    throw refuse(std::string("cannot be read (") + std::strerror(errno) + ")");
  const ParsedSeal seal = parse_seal(std::string_view(buffer.data(), head_bytes), static_cast<std::size_t>(size));
  if (seal.problem) throw refuse(*seal.problem);
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  if (!ctx || EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) != 1) {
    EVP_MD_CTX_free(ctx);
    throw std::runtime_error("SHA-256 (OpenSSL EVP_DigestInit_ex) failed");
  }
  std::uintmax_t hashed = 0;
  bool ok = true;
  while (ok && in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const auto got = static_cast<std::size_t>(in.gcount());
    if (got == 0) break;
    ok = EVP_DigestUpdate(ctx, buffer.data(), got) == 1;
    hashed += got;
  }
  unsigned char actual[kDigestBytes];
  unsigned int n = 0;
  ok = ok && EVP_DigestFinal_ex(ctx, actual, &n) == 1 && n == kDigestBytes;
  EVP_MD_CTX_free(ctx);
  if (!ok) throw std::runtime_error("SHA-256 (OpenSSL EVP_Digest) failed");
  if (hashed + seal_block_bytes != size) throw refuse("it changed while it was read");
  if (const auto problem = compare_digests(actual, seal.digest)) throw refuse(*problem);
}

}  // namespace thixodem::io
