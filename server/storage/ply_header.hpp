// Internal: a PLY header parser (http://paulbourke.net/dataformats/ply/), enough for
// point-like files such as 3DGS splats, and raw file input. Not part of the public API.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

// The readers copy binary PLY data straight into host numbers: little-endian data as they
// are, big-endian data byte-reversed.
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the PLY readers assume a little-endian host"
#endif

namespace rmgs::storage::detail {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };
enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

std::size_t ply_type_size(PlyType t);
const char* ply_type_name(PlyType t);
const char* ply_format_name(PlyFormat f);

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;  // item type for a list
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;  // lists only
  std::size_t offset = 0;                // byte offset in a binary row (scalar elements only)
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
  bool has_list = false;
  std::size_t stride = 0;  // bytes per binary row; meaningful only when !has_list

  // Index of the property named `name`, or -1.
  int find(std::string_view name) const;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::kBinaryLittleEndian;
  std::vector<PlyElement> elements;
  std::size_t header_bytes = 0;  // offset of the body (just past "end_header\n")
};

// The bytes of (a prefix of) a regular file, read in one go and NUL-terminated; owns them.
// Large buffers ask for transparent huge pages: on VMs, first-touch faults on 4 KiB pages
// cost several times the read itself.
class FileBytes {
 public:
  // Reads min(file size, max_bytes) bytes. Throws core::InputError("<path>: ...").
  FileBytes(const std::string& path, std::size_t max_bytes);
  ~FileBytes();
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;

  const char* data() const { return data_; }
  std::size_t size() const { return size_; }            // bytes read
  std::size_t file_size() const { return file_size_; }  // bytes in the file
  std::string_view view() const { return {data_, size_}; }

 private:
  char* data_ = nullptr;
  std::size_t size_ = 0, file_size_ = 0, mapped_ = 0;
};

// Asks the kernel to back [p, p + bytes) with huge pages (a hint; page-aligned inward; a
// no-op where unsupported). Call it on untouched memory, e.g. right after vector::reserve.
void advise_huge_pages(void* p, std::size_t bytes);

// Whitespace-separated tokens of an ascii body (NUL-terminated, as FileBytes gives it).
class PlyTokens {
 public:
  explicit PlyTokens(const char* p) : p_(p) {}
  // The next token in `tok`; false at the end of the data.
  bool next(std::string_view& tok);

 private:
  const char* p_;
};

// A number of an ascii body (integer or floating point, the whole token), into `out`.
bool parse_ply_number(std::string_view tok, double& out);

// Parses the header at the start of `data`, which must hold the whole header (the body may
// follow). Throws core::InputError("<path>: <problem>") for anything malformed.
PlyHeader parse_ply_header(std::string_view data, const std::string& path);

}  // namespace rmgs::storage::detail
