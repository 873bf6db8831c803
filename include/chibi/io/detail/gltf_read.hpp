#pragma once
/// @file io/detail/gltf_read.hpp
/// @brief The glTF 2.0 reader behind chibi::io::read_gltf (chibi/io/gltf.hpp): the container
/// (.glb chunks or .gltf JSON), buffers, buffer views and accessors (strides, every component
/// type, normalized integers, sparse), the node hierarchy and its transforms, primitives merged
/// into one welded surface, materials, images and the skin. Included by chibi/io/gltf.hpp after
/// its public types. Every read is bounds-checked; every error names the file and the element.

#include "chibi/error.hpp"
#include "chibi/io/detail/common.hpp"
#include "chibi/io/detail/gltf.hpp"
#include "chibi/io/detail/json.hpp"
#include "chibi/io/file.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

namespace chibi::detail::io::gltf {

using json::Value;

/// glTF's component types and their sizes.
inline int component_size(int type) {
  switch (type) {
    case 5120:  // BYTE
    case 5121:  // UNSIGNED_BYTE
      return 1;
    case 5122:  // SHORT
    case 5123:  // UNSIGNED_SHORT
      return 2;
    case 5125:  // UNSIGNED_INT
    case 5126:  // FLOAT
      return 4;
    default:
      return 0;
  }
}

/// Components of an accessor type ("VEC3": 3), 0 for an unknown type; rows of its columns.
inline int type_components(const std::string& t, int* rows = nullptr) {
  const std::pair<const char*, int> types[] = {{"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4},
                                               {"MAT2", 4},   {"MAT3", 9}, {"MAT4", 16}};
  for (const auto& [name, n] : types)
    if (t == name) {
      if (rows) *rows = t.rfind("MAT", 0) == 0 ? (n == 4 ? 2 : n == 9 ? 3 : 4) : n;
      return n;
    }
  return 0;
}

/// Strict base64 (RFC 4648, with padding); false for anything else.
inline bool decode_base64(std::string_view in, std::string& out) {
  auto digit = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  if (in.size() % 4) return false;
  out.clear();
  out.reserve(in.size() / 4 * 3);
  for (std::size_t i = 0; i < in.size(); i += 4) {
    int d[4];
    int pad = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = in[i + static_cast<std::size_t>(k)];
      if (c == '=' && i + 4 == in.size() && k >= 2) {
        d[k] = 0;
        ++pad;
      } else {
        if (pad) return false;  // data after '='
        d[k] = digit(c);
        if (d[k] < 0) return false;
      }
    }
    const std::uint32_t t = (static_cast<std::uint32_t>(d[0]) << 18) | (static_cast<std::uint32_t>(d[1]) << 12) |
                            (static_cast<std::uint32_t>(d[2]) << 6) | static_cast<std::uint32_t>(d[3]);
    out += static_cast<char>((t >> 16) & 0xFF);
    if (pad < 2) out += static_cast<char>((t >> 8) & 0xFF);
    if (pad < 1) out += static_cast<char>(t & 0xFF);
  }
  return true;
}

/// A little-endian unsigned integer of n bytes at p.
inline std::uint32_t read_le(const char* p, int n) {
  std::uint32_t v = 0;
  for (int k = n - 1; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(p[k]);
  return v;
}

/// One accessor's values as doubles: count elements of `components` values each.
struct AccessorData {
  std::size_t count = 0;
  int components = 0;
  int component_type = 0;
  std::vector<double> values;  ///< count * components
  double operator()(std::size_t e, int k) const { return values[e * static_cast<std::size_t>(components) + k]; }
};

/// What the reader gives back (the public GltfModel is filled from it).
struct ReadSkin {
  std::vector<int> joint_nodes;
  Eigen::MatrixXd W;  ///< #V by #joints
};

/// The reader: the JSON, the buffers, and what has been read of them.
class Reader {
 public:
  Reader(std::string bytes, std::string source, std::filesystem::path folder, bool files_allowed,
         std::vector<std::string>& warnings)
      : bytes_(std::move(bytes)),
        source_(std::move(source)),
        folder_(std::move(folder)),
        files_allowed_(files_allowed),
        warnings_(warnings) {
    container();
  }

  const Value& doc() const { return doc_; }

  // === errors and JSON access

  template <class... Args>
  [[noreturn]] void error(const std::string& where, Args&&... args) const {
    fail(ErrorCode::parse_error, "read_gltf", where, ": ", std::forward<Args>(args)..., " (", source_, ")");
  }
  template <class... Args>
  [[noreturn]] void unsupported(const std::string& where, Args&&... args) const {
    fail(ErrorCode::unsupported, "read_gltf", where, ": ", std::forward<Args>(args)..., " (", source_, ")");
  }
  void warn(const std::string& w) { warnings_.push_back(w + " (" + source_ + ")"); }

  /// obj's extras as compact JSON text, "" when it has none.
  static std::string extras(const Value& obj) {
    const Value* e = obj.find("extras");
    return e ? json::to_text(*e, "read_gltf") : std::string();
  }
  /// Notes obj's extensions that are not in `kept` as left out (one warning per extension, given
  /// by flush_extensions, naming the first place and how many more).
  void drop_extensions(const Value& obj, const std::string& where, std::initializer_list<const char*> kept = {}) {
    const Value* e = obj.find("extensions");
    if (!e) return;
    if (!e->is_object()) error(where + ".extensions", "expected an object");
    for (const auto& m : e->members) {
      if (std::find_if(kept.begin(), kept.end(), [&](const char* k) { return m.first == k; }) != kept.end()) continue;
      auto it = std::find_if(dropped_.begin(), dropped_.end(), [&](const auto& d) { return d.name == m.first; });
      if (it == dropped_.end())
        dropped_.push_back({m.first, where, 0});
      else
        ++it->more;
    }
  }
  void flush_extensions() {
    for (const auto& d : dropped_)
      warn("the extension '" + d.name.substr(0, 60) + "' is left out (on " + d.where +
           (d.more ? " and " + std::to_string(d.more) + " more" : std::string()) + "): chibi does not carry it");
    dropped_.clear();
  }

  /// The array doc[key] (an empty one when absent).
  const std::vector<Value>& list(const std::string& key) const {
    static const std::vector<Value> none;
    const Value* v = doc_.find(key);
    if (!v) return none;
    if (!v->is_array()) error(key, "expected an array, got ", json::type_name(v->type));
    return v->items;
  }
  /// doc[key][i], an object; `from` names the reference in messages.
  const Value& element(const std::string& key, long long i, const std::string& from) const {
    const auto& l = list(key);
    if (i < 0 || i >= static_cast<long long>(l.size()))
      error(from, "refers to ", key, "[", i, "] but the file has ", l.size(), " ", key);
    const Value& v = l[static_cast<std::size_t>(i)];
    if (!v.is_object()) error(key + "[" + std::to_string(i) + "]", "expected an object");
    return v;
  }
  /// A non-negative integer member (default when absent).
  long long integer(const Value& obj, const char* key, const std::string& where, long long dflt = -1,
                    long long max = std::numeric_limits<std::int32_t>::max()) const {
    const Value* v = obj.find(key);
    if (!v) return dflt;
    if (!v->is_number() || v->number != std::floor(v->number) || v->number < 0 || v->number > double(max))
      error(where + "." + key, "expected an integer from 0 to ", max);
    return static_cast<long long>(v->number);
  }
  long long required_integer(const Value& obj, const char* key, const std::string& where,
                             long long max = std::numeric_limits<std::int32_t>::max()) const {
    if (!obj.find(key)) error(where, "has no ", key);
    return integer(obj, key, where, -1, max);
  }
  std::string string(const Value& obj, const char* key, const std::string& where, std::string dflt = {}) const {
    const Value* v = obj.find(key);
    if (!v) return dflt;
    if (!v->is_string()) error(where + "." + key, "expected a string");
    return v->string;
  }
  double number(const Value& obj, const char* key, const std::string& where, double dflt) const {
    const Value* v = obj.find(key);
    if (!v) return dflt;
    if (!v->is_number()) error(where + "." + key, "expected a number");
    return v->number;
  }
  /// n numbers of obj[key] into out (left unchanged when absent).
  void numbers(const Value& obj, const char* key, const std::string& where, double* out, std::size_t n) const {
    const Value* v = obj.find(key);
    if (!v) return;
    if (!v->is_array() || v->items.size() != n) error(where + "." + key, "expected an array of ", n, " numbers");
    for (std::size_t k = 0; k < n; ++k) {
      if (!v->items[k].is_number()) error(where + "." + key, "expected an array of ", n, " numbers");
      out[k] = v->items[k].number;
    }
  }

  // === buffers and views

  /// The bytes of a URI: a base64 data URI, or (reading a file) a relative path beside it.
  std::string uri_bytes(const std::string& uri, const std::string& where) const {
    if (uri.rfind("data:", 0) == 0) {
      const auto comma = uri.find(',');
      if (comma == std::string::npos || comma < 12 || uri.compare(comma - 7, 7, ";base64") != 0)
        unsupported(where, "a data URI that is not base64");
      std::string out;
      if (!decode_base64(std::string_view(uri).substr(comma + 1), out)) error(where, "bad base64 in its data URI");
      return out;
    }
    const auto colon = uri.find(':'), slash = uri.find('/');
    if (colon != std::string::npos && (slash == std::string::npos || colon < slash))
      unsupported(where, "the URI '", uri.substr(0, 60), "' is not a relative file name (nothing is fetched)");
    if (uri.empty() || uri[0] == '/' || uri[0] == '\\') unsupported(where, "the URI '", uri, "' is not relative");
    if (!files_allowed_) unsupported(where, "the URI '", uri, "' names a file, and this input was not read from one");
    std::string path;  // percent-decoded
    for (std::size_t i = 0; i < uri.size(); ++i) {
      if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
          std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
        path += static_cast<char>(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
        i += 2;
      } else {
        path += uri[i];
      }
    }
    return chibi::io::read_file(folder_ / path, "read_gltf");
  }

  /// The bytes of buffers[b] (its byteLength of them), loaded once.
  std::string_view buffer(long long b, const std::string& from) {
    const Value& buf = element("buffers", b, from);
    const std::string where = "buffers[" + std::to_string(b) + "]";
    auto it = buffers_.find(b);
    if (it == buffers_.end()) {
      std::string data;
      if (!buf.find("uri")) {
        if (b != 0 || !has_bin_) error(where, "has no uri, and the file has no binary chunk");
        data.assign(bin_);
      } else {
        data = uri_bytes(string(buf, "uri", where), where);
      }
      it = buffers_.emplace(b, std::move(data)).first;
    }
    const long long length = required_integer(buf, "byteLength", where, std::numeric_limits<std::int64_t>::max());
    if (static_cast<std::uint64_t>(length) > it->second.size())
      error(where, "byteLength is ", length, " but the data has ", it->second.size(), " bytes");
    return std::string_view(it->second).substr(0, static_cast<std::size_t>(length));
  }

  struct ViewData {
    std::string_view bytes;
    long long stride = 0;  ///< 0: tightly packed
  };

  ViewData view(long long v, const std::string& from) {
    const Value& bv = element("bufferViews", v, from);
    const std::string where = "bufferViews[" + std::to_string(v) + "]";
    const std::string_view buf = buffer(required_integer(bv, "buffer", where), where);
    const auto max64 = std::numeric_limits<std::int64_t>::max();
    const long long offset = integer(bv, "byteOffset", where, 0, max64);
    const long long length = required_integer(bv, "byteLength", where, max64);
    if (static_cast<std::uint64_t>(offset) > buf.size() ||
        static_cast<std::uint64_t>(length) > buf.size() - static_cast<std::uint64_t>(offset))
      error(where, "bytes ", offset, " to ", offset + length, " pass the end of its buffer (", buf.size(), " bytes)");
    ViewData d;
    d.bytes = buf.substr(static_cast<std::size_t>(offset), static_cast<std::size_t>(length));
    d.stride = integer(bv, "byteStride", where, 0, 252);
    if (d.stride != 0 && (d.stride < 4 || d.stride % 4 != 0))
      error(where, "byteStride ", d.stride, " is not a multiple of 4 from 4 to 252");
    return d;
  }

  // === accessors

  /// Reads accessors[a] as doubles (normalized integers mapped to [0, 1] or [-1, 1], as the
  /// glTF spec says), checking its type against `types` (e.g. {"VEC3"}) and its component type
  /// against `components` (empty: any).
  AccessorData accessor(long long a, const std::string& from, std::initializer_list<const char*> types,
                        std::initializer_list<int> components = {}) {
    const Value& acc = element("accessors", a, from);
    const std::string where = "accessors[" + std::to_string(a) + "]";
    AccessorData d;
    const std::string type = string(acc, "type", where);
    int rows = 0;
    d.components = type_components(type, &rows);
    if (d.components == 0) error(where, "unknown type '", type.substr(0, 20), "'");
    if (std::find_if(types.begin(), types.end(), [&](const char* t) { return type == t; }) == types.end()) {
      std::string want;
      for (const char* t : types) want += (want.empty() ? "" : " or ") + std::string(t);
      error(where, "is ", type, " but ", from, " needs ", want);
    }
    d.component_type = static_cast<int>(required_integer(acc, "componentType", where));
    const int cs = component_size(d.component_type);
    if (cs == 0) error(where, "unknown componentType ", d.component_type);
    if (components.size() && std::find(components.begin(), components.end(), d.component_type) == components.end())
      error(where, "componentType ", d.component_type, " is not allowed for ", from);
    const bool normalized =
        acc.find("normalized") && acc.find("normalized")->is_boolean() && acc.find("normalized")->boolean;
    if (normalized && (d.component_type == 5125 || d.component_type == 5126))
      error(where, "normalized is only for byte and short components");
    const long long count = required_integer(acc, "count", where, std::numeric_limits<std::int64_t>::max());
    if (count < 1) error(where, "count is 0");
    // a matrix column starts at a 4-byte boundary (MAT2 and MAT3 of bytes, MAT3 of shorts)
    const int cols = d.components / rows;
    const long long column_bytes = (rows * cs + 3) / 4 * 4;
    const long long element_bytes = cols > 1 ? cols * column_bytes : static_cast<long long>(d.components) * cs;
    const bool padded_columns = cols > 1 && column_bytes != rows * cs;
    constexpr long long kMaxSynthetic = 1ll << 26;  // elements of an accessor without a buffer view
    std::string_view bytes;
    long long stride = element_bytes;
    if (acc.find("bufferView")) {
      const ViewData vd = view(required_integer(acc, "bufferView", where), where);
      const long long offset = integer(acc, "byteOffset", where, 0, std::numeric_limits<std::int64_t>::max());
      if (offset % cs) error(where, "byteOffset ", offset, " is not a multiple of its component size ", cs);
      if (vd.stride) stride = vd.stride;
      if (stride < element_bytes) error(where, "byteStride ", stride, " is less than an element (", element_bytes, ")");
      const auto size = static_cast<long long>(vd.bytes.size());
      if (offset > size || element_bytes > size - offset || (count - 1) > (size - offset - element_bytes) / stride)
        error(where, count, " elements of ", element_bytes, " bytes from byte ", offset, " (stride ", stride,
              ") pass the end of its buffer view (", size, " bytes)");
      bytes = vd.bytes.substr(static_cast<std::size_t>(offset));
    } else if (count > kMaxSynthetic) {
      error(where, "count ", count, " without a bufferView is more than ", kMaxSynthetic);
    }
    d.count = static_cast<std::size_t>(count);
    d.values.assign(d.count * static_cast<std::size_t>(d.components), 0.0);
    auto decode = [&](const char* p) -> double {
      const std::uint32_t u = read_le(p, cs);
      switch (d.component_type) {
        case 5120: {
          const auto v = static_cast<std::int8_t>(u);
          return normalized ? std::max(v / 127.0, -1.0) : v;
        }
        case 5121:
          return normalized ? u / 255.0 : u;
        case 5122: {
          const auto v = static_cast<std::int16_t>(u);
          return normalized ? std::max(v / 32767.0, -1.0) : v;
        }
        case 5123:
          return normalized ? u / 65535.0 : u;
        case 5125:
          return u;
        default: {
          float f = 0;
          std::memcpy(&f, &u, 4);
          return f;
        }
      }
    };
    if (!bytes.empty() || acc.find("bufferView"))
      for (std::size_t e = 0; e < d.count; ++e) {
        const char* base = bytes.data() + static_cast<long long>(e) * stride;
        for (int k = 0; k < d.components; ++k) {
          const long long at = padded_columns ? (k / rows) * column_bytes + (k % rows) * cs : k * cs;
          d.values[e * static_cast<std::size_t>(d.components) + static_cast<std::size_t>(k)] = decode(base + at);
        }
      }
    if (const Value* sp = acc.find("sparse")) sparse(*sp, where + ".sparse", d, cs, element_bytes, decode);
    for (const double x : d.values)
      if (!std::isfinite(x)) error(where, "holds a value that is not finite");
    return d;
  }

  template <class Decode>
  void sparse(const Value& sp, const std::string& where, AccessorData& d, int cs, long long element_bytes,
              Decode& decode) {
    if (!sp.is_object()) error(where, "expected an object");
    if (cs * d.components != element_bytes) unsupported(where, "a sparse matrix accessor with padded columns");
    const long long n = required_integer(sp, "count", where, std::numeric_limits<std::int64_t>::max());
    if (n < 1 || static_cast<std::size_t>(n) > d.count) error(where, "count ", n, " is not from 1 to ", d.count);
    const Value* idx = sp.find("indices");
    const Value* val = sp.find("values");
    if (!idx || !idx->is_object() || !val || !val->is_object()) error(where, "needs indices and values objects");
    const int it = static_cast<int>(required_integer(*idx, "componentType", where + ".indices"));
    const int is = it == 5121 || it == 5123 || it == 5125 ? component_size(it) : 0;
    if (!is) error(where + ".indices", "componentType ", it, " is not an unsigned integer type");
    auto range = [&](const Value& o, const std::string& w, long long elem) {
      const ViewData vd = view(required_integer(o, "bufferView", w), w);
      const long long off = integer(o, "byteOffset", w, 0, std::numeric_limits<std::int64_t>::max());
      const auto size = static_cast<long long>(vd.bytes.size());
      if (off > size || n > (size - off) / elem)
        error(w, n, " elements of ", elem, " bytes from byte ", off, " pass the end of its buffer view (", size,
              " bytes)");
      return vd.bytes.substr(static_cast<std::size_t>(off));
    };
    const std::string_view ib = range(*idx, where + ".indices", is);
    const std::string_view vb = range(*val, where + ".values", element_bytes);
    for (long long k = 0; k < n; ++k) {
      const std::uint32_t e = read_le(ib.data() + k * is, is);
      if (e >= d.count)
        error(where + ".indices", "index ", e, " at ", k, " but the accessor has ", d.count, " elements");
      for (int c = 0; c < d.components; ++c)
        d.values[e * static_cast<std::size_t>(d.components) + static_cast<std::size_t>(c)] =
            decode(vb.data() + k * element_bytes + c * cs);
    }
  }

 private:
  std::string bytes_;
  std::string source_;
  std::filesystem::path folder_;
  bool files_allowed_ = false;
  std::vector<std::string>& warnings_;
  Value doc_;
  std::string_view bin_;
  bool has_bin_ = false;
  std::map<long long, std::string> buffers_;
  struct Dropped {
    std::string name, where;
    int more = 0;
  };
  std::vector<Dropped> dropped_;  ///< extensions left out, in order of first sight

  /// .glb (header, JSON chunk, optional BIN chunk) or JSON text.
  void container() {
    std::string_view json_text = bytes_;
    if (bytes_.size() >= 4 && bytes_.compare(0, 4, "glTF") == 0) {
      if (bytes_.size() < 20) error("the GLB header", "the file has ", bytes_.size(), " bytes (at least 20 needed)");
      const std::uint32_t version = read_le(&bytes_[4], 4), length = read_le(&bytes_[8], 4);
      if (version != 2) unsupported("the GLB header", "version ", version, " (only glTF 2 is read)");
      if (length != bytes_.size())
        error("the GLB header", "the length is ", length, " bytes but the file has ", bytes_.size(), " (truncated?)");
      bool have_json = false;
      for (std::size_t at = 12; at < bytes_.size();) {
        if (bytes_.size() - at < 8) error("the GLB chunk at byte " + std::to_string(at), "a truncated chunk header");
        const std::uint32_t clen = read_le(&bytes_[at], 4), ctype = read_le(&bytes_[at + 4], 4);
        const std::string where = "the GLB chunk at byte " + std::to_string(at);
        if (clen > bytes_.size() - at - 8)
          error(where, "its length ", clen, " passes the end of the file (", bytes_.size() - at - 8, " bytes left)");
        const std::string_view data = std::string_view(bytes_).substr(at + 8, clen);
        if (!have_json) {
          if (ctype != 0x4E4F534Au) error(where, "the first chunk must be JSON");
          json_text = data;
          have_json = true;
        } else if (ctype == 0x004E4942u && !has_bin_) {
          bin_ = data;
          has_bin_ = true;
        }  // other chunks are ignored, as the spec asks
        at += 8 + static_cast<std::size_t>(clen);
      }
      if (!have_json) error("the GLB header", "no JSON chunk");
    }
    if (!valid_utf8(json_text)) error("the JSON", "it is not valid UTF-8");
    doc_ = json::parse(json_text, "read_gltf", source_);
    if (!doc_.is_object()) error("the JSON", "the top level is not an object");
    const Value* asset = doc_.find("asset");
    if (!asset || !asset->is_object()) error("asset", "missing (not a glTF file?)");
    const std::string version = string(*asset, "version", "asset");
    if (version.rfind("2.", 0) != 0) unsupported("asset.version", "'", version.substr(0, 20), "' (only 2.x is read)");
    // extensions the file cannot be read without
    static const char* known[] = {"KHR_mesh_quantization", "KHR_materials_unlit", "KHR_texture_transform",
                                  "KHR_materials_emissive_strength"};
    for (const Value& e : list("extensionsRequired")) {
      if (!e.is_string()) error("extensionsRequired", "expected strings");
      if (std::find(std::begin(known), std::end(known), e.string) == std::end(known))
        unsupported("extensionsRequired", "the extension '", e.string.substr(0, 60),
                    "' is needed to read this file and chibi does not implement it");
    }
  }
};

// === transforms

/// A node's local transform: its matrix, or T * R * S.
inline Eigen::Matrix4d node_matrix(const Reader& r, const Value& node, const std::string& where) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  if (node.find("matrix")) {
    double m[16];
    r.numbers(node, "matrix", where, m, 16);
    for (int c = 0; c < 4; ++c)
      for (int k = 0; k < 4; ++k) M(k, c) = m[4 * c + k];  // column-major
  } else {
    double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
    r.numbers(node, "translation", where, t, 3);
    r.numbers(node, "rotation", where, q, 4);
    r.numbers(node, "scale", where, s, 3);
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(n > 0)) r.error(where + ".rotation", "a zero quaternion");
    const double x = q[0] / n, y = q[1] / n, z = q[2] / n, w = q[3] / n;
    Eigen::Matrix3d R;
    R << 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),  //
        2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),   //
        2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y);
    for (int c = 0; c < 3; ++c) M.block<3, 1>(0, c) = R.col(c) * s[c];
    M.block<3, 1>(0, 3) = Eigen::Vector3d(t[0], t[1], t[2]);
  }
  if (!M.allFinite()) r.error(where, "its transform is not finite");
  return M;
}

/// The node tree: each node's parent (-1 for none) and world transform.
struct NodeTree {
  std::vector<long long> parent;
  std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>> world;
};

inline NodeTree node_tree(const Reader& r) {
  const auto& nodes = r.list("nodes");
  const std::size_t n = nodes.size();
  NodeTree t;
  t.parent.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::string where = "nodes[" + std::to_string(i) + "]";
    if (!nodes[i].is_object()) r.error(where, "expected an object");
    const Value* ch = nodes[i].find("children");
    if (!ch) continue;
    if (!ch->is_array()) r.error(where + ".children", "expected an array");
    for (const Value& c : ch->items) {
      if (!c.is_number() || c.number != std::floor(c.number) || c.number < 0 || c.number >= double(n))
        r.error(where + ".children", "a child that is not a node index below ", n);
      const auto k = static_cast<std::size_t>(c.number);
      if (t.parent[k] >= 0)
        r.error("nodes[" + std::to_string(k) + "]", "is a child of both nodes[", t.parent[k], "] and ", where);
      t.parent[k] = static_cast<long long>(i);
    }
  }
  std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>> local(n);
  for (std::size_t i = 0; i < n; ++i) local[i] = node_matrix(r, nodes[i], "nodes[" + std::to_string(i) + "]");
  t.world.assign(n, Eigen::Matrix4d::Identity());
  std::vector<char> done(n, 0);
  std::vector<std::size_t> chain;
  for (std::size_t i = 0; i < n; ++i) {
    chain.clear();
    for (long long k = static_cast<long long>(i); k >= 0 && !done[static_cast<std::size_t>(k)];
         k = t.parent[static_cast<std::size_t>(k)]) {
      chain.push_back(static_cast<std::size_t>(k));
      if (chain.size() > n) r.error("nodes[" + std::to_string(i) + "]", "is on a cycle of children");
    }
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      const long long p = t.parent[*it];
      t.world[*it] = p < 0 ? local[*it] : Eigen::Matrix4d(t.world[static_cast<std::size_t>(p)] * local[*it]);
      if (!t.world[*it].allFinite()) r.error("nodes[" + std::to_string(*it) + "]", "its world transform overflows");
      done[*it] = 1;
    }
  }
  return t;
}

/// The nodes of the default scene (`scene`, else scenes[0], else every root node), parents first.
inline std::vector<std::size_t> scene_nodes(const Reader& r, const NodeTree& t) {
  std::vector<std::size_t> roots;
  const auto& scenes = r.list("scenes");
  const std::size_t n = t.parent.size();
  if (!scenes.empty()) {
    const long long s = r.integer(r.doc(), "scene", "the file", 0);
    const Value& sc = r.element("scenes", s, "scene");
    const std::string where = "scenes[" + std::to_string(s) + "]";
    if (const Value* ns = sc.find("nodes")) {
      if (!ns->is_array()) r.error(where + ".nodes", "expected an array");
      for (const Value& v : ns->items) {
        if (!v.is_number() || v.number != std::floor(v.number) || v.number < 0 || v.number >= double(n))
          r.error(where + ".nodes", "an entry that is not a node index below ", n);
        const auto k = static_cast<std::size_t>(v.number);
        if (t.parent[k] >= 0) r.error(where + ".nodes", "nodes[", k, "] is listed but is not a root");
        if (std::find(roots.begin(), roots.end(), k) != roots.end())
          r.error(where + ".nodes", "nodes[", k, "] is listed twice");
        roots.push_back(k);
      }
    }
  } else {
    for (std::size_t i = 0; i < n; ++i)
      if (t.parent[i] < 0) roots.push_back(i);
  }
  std::vector<std::vector<std::size_t>> children(n);
  for (std::size_t i = 0; i < n; ++i)
    if (t.parent[i] >= 0) children[static_cast<std::size_t>(t.parent[i])].push_back(i);
  std::vector<std::size_t> order, stack(roots.rbegin(), roots.rend());  // depth first, in file order
  while (!stack.empty()) {
    const std::size_t k = stack.back();
    stack.pop_back();
    order.push_back(k);
    stack.insert(stack.end(), children[k].rbegin(), children[k].rend());
  }
  return order;
}

// === the surface

/// Welds exactly equal positions (bit for bit) into one vertex.
struct Welder {
  struct Hash {
    std::size_t operator()(const std::array<std::uint64_t, 3>& k) const {
      return static_cast<std::size_t>(k[0] * 0x9E3779B97F4A7C15ull ^ (k[1] + 0x632BE59BD9B4E019ull) * 31 ^ k[2]);
    }
  };
  std::unordered_map<std::array<std::uint64_t, 3>, int, Hash> index;
  std::vector<double> positions;
  int add(const Eigen::Vector3d& p) {
    std::array<std::uint64_t, 3> key{};
    for (int k = 0; k < 3; ++k) {
      const double x = p[k] == 0 ? 0.0 : p[k];  // -0 and +0 are one position
      std::memcpy(&key[static_cast<std::size_t>(k)], &x, 8);
    }
    const auto [it, fresh] = index.emplace(key, static_cast<int>(positions.size() / 3));
    if (fresh)
      for (int k = 0; k < 3; ++k) positions.push_back(p[k] == 0 ? 0.0 : p[k]);
    return it->second;
  }
};

// === materials and images

/// The bytes of images[i] (PNG or JPEG), or "" with a warning.
inline std::string image_bytes(Reader& r, long long i, const std::string& from, std::string& name) {
  const Value& im = r.element("images", i, from);
  const std::string where = "images[" + std::to_string(i) + "]";
  std::string bytes;
  if (im.find("uri")) {
    try {  // an image that cannot be had costs its texture, not the file
      bytes = r.uri_bytes(r.string(im, "uri", where), where);
    } catch (const Error& e) {
      if (e.code() != ErrorCode::io_error && e.code() != ErrorCode::unsupported) throw;
      r.warn(where + ": its texture is left out: " + e.what());
      return {};
    }
    name = r.string(im, "name", where,
                    r.string(im, "uri", where).rfind("data:", 0) == 0 ? "" : r.string(im, "uri", where));
  } else {
    const auto v = r.view(r.required_integer(im, "bufferView", where), where);
    bytes.assign(v.bytes);
    name = r.string(im, "name", where);
  }
  if (*image_mime_type(bytes) == '\0') {
    r.warn(where + " is neither PNG nor JPEG; its texture is left out");
    return {};
  }
  return bytes;
}

/// samplers[i]'s filters and wraps; a value glTF does not define is left out with a warning.
inline chibi::io::GltfSampler read_sampler(Reader& r, long long i, const std::string& from) {
  chibi::io::GltfSampler out{0, 0, 10497, 10497};  // glTF's defaults: no filter given, repeat
  if (i < 0) return out;
  const Value& sm = r.element("samplers", i, from);
  const std::string where = "samplers[" + std::to_string(i) + "]";
  auto get = [&](const char* key, int& field, std::initializer_list<int> allowed) {
    const long long v = r.integer(sm, key, where, -1, 1 << 20);
    if (v < 0) return;
    if (std::find(allowed.begin(), allowed.end(), static_cast<int>(v)) == allowed.end())
      r.warn(where + "." + key + " " + std::to_string(v) + " is not a glTF value; left out");
    else
      field = static_cast<int>(v);
  };
  get("magFilter", out.mag_filter, {9728, 9729});
  get("minFilter", out.min_filter, {9728, 9729, 9984, 9985, 9986, 9987});
  get("wrapS", out.wrap_s, {33071, 33648, 10497});
  get("wrapT", out.wrap_t, {33071, 33648, 10497});
  r.drop_extensions(sm, where);
  return out;
}

/// A texture reference (textureInfo) of a material into t: its image, sampler, scale or strength
/// (`scale_key`), KHR_texture_transform. TEXCOORD_1 or later is read as TEXCOORD_0 (a warning).
inline void read_texture(Reader& r, const Value& info, const std::string& where, chibi::io::GltfTexture& t,
                         const char* scale_key = nullptr) {
  if (!info.is_object()) r.error(where, "expected an object");
  if (r.integer(info, "texCoord", where, 0) != 0) r.warn(where + " uses TEXCOORD_1 or later; read as TEXCOORD_0");
  if (scale_key) t.scale = r.number(info, scale_key, where, 1.0);
  if (!std::isfinite(t.scale)) t.scale = 1;
  if (const Value* ext = info.find("extensions")) {
    r.drop_extensions(info, where, {"KHR_texture_transform"});
    if (const Value* tt = ext->find("KHR_texture_transform")) {
      if (!tt->is_object()) r.error(where + ".extensions.KHR_texture_transform", "expected an object");
      Value kept = *tt;  // its own texCoord goes too: the output has TEXCOORD_0 only
      const auto tc =
          std::find_if(kept.members.begin(), kept.members.end(), [](const auto& m) { return m.first == "texCoord"; });
      if (tc != kept.members.end()) {
        if (!(tc->second.is_number() && tc->second.number == 0))
          r.warn(where + ".extensions.KHR_texture_transform.texCoord is not 0; read as TEXCOORD_0");
        kept.members.erase(tc);
      }
      t.extensions = "{\"KHR_texture_transform\":" + json::to_text(kept, "read_gltf") + "}";
    }
  }
  const long long ti = r.required_integer(info, "index", where);
  const Value& tx = r.element("textures", ti, where);
  const std::string tw = "textures[" + std::to_string(ti) + "]";
  r.drop_extensions(tx, tw);
  const long long src = r.integer(tx, "source", tw);
  if (src < 0) {
    r.warn(tw + " has no PNG or JPEG source; left out");
    t.extensions.clear();
    return;
  }
  t.image = image_bytes(r, src, tw + ".source", t.image_name);
  t.sampler = read_sampler(r, r.integer(tx, "sampler", tw), tw + ".sampler");
  if (t.image.empty()) t.extensions.clear();
}

inline std::vector<chibi::io::GltfMaterial> read_materials(Reader& r) {
  std::vector<chibi::io::GltfMaterial> out;
  const auto& mats = r.list("materials");
  for (std::size_t i = 0; i < mats.size(); ++i) {
    const std::string where = "materials[" + std::to_string(i) + "]";
    const Value& m = r.element("materials", static_cast<long long>(i), "materials");
    chibi::io::GltfMaterial g;
    g.name = r.string(m, "name", where);
    g.double_sided = m.find("doubleSided") && m.find("doubleSided")->is_boolean() && m.find("doubleSided")->boolean;
    g.alpha_mode = r.string(m, "alphaMode", where, "OPAQUE");
    if (g.alpha_mode != "OPAQUE" && g.alpha_mode != "MASK" && g.alpha_mode != "BLEND")
      r.error(where + ".alphaMode", "'", g.alpha_mode.substr(0, 20), "' is not OPAQUE, MASK or BLEND");
    g.alpha_cutoff = r.number(m, "alphaCutoff", where, 0.5);
    double e[3] = {0, 0, 0};
    r.numbers(m, "emissiveFactor", where, e, 3);
    for (int k = 0; k < 3; ++k) g.emissive[static_cast<std::size_t>(k)] = std::clamp(e[k], 0.0, 1.0);
    if (const Value* t = m.find("normalTexture"))
      read_texture(r, *t, where + ".normalTexture", g.normal_texture, "scale");
    if (const Value* t = m.find("occlusionTexture"))
      read_texture(r, *t, where + ".occlusionTexture", g.occlusion_texture, "strength");
    if (const Value* t = m.find("emissiveTexture")) read_texture(r, *t, where + ".emissiveTexture", g.emissive_texture);
    if (const Value* pbr = m.find("pbrMetallicRoughness")) {
      const std::string pw = where + ".pbrMetallicRoughness";
      if (!pbr->is_object()) r.error(pw, "expected an object");
      double c[4] = {1, 1, 1, 1};
      r.numbers(*pbr, "baseColorFactor", pw, c, 4);
      for (int k = 0; k < 4; ++k) g.base_color[static_cast<std::size_t>(k)] = std::clamp(c[k], 0.0, 1.0);
      g.metallic = std::clamp(r.number(*pbr, "metallicFactor", pw, 1.0), 0.0, 1.0);
      g.roughness = std::clamp(r.number(*pbr, "roughnessFactor", pw, 1.0), 0.0, 1.0);
      if (const Value* t = pbr->find("metallicRoughnessTexture"))
        read_texture(r, *t, pw + ".metallicRoughnessTexture", g.metallic_roughness_texture);
      if (const Value* t = pbr->find("baseColorTexture"))
        read_texture(r, *t, pw + ".baseColorTexture", g.base_color_texture);
      r.drop_extensions(*pbr, pw);
    } else {
      g.metallic = g.roughness = 1;  // glTF's defaults
    }
    // === extensions the output still satisfies: unlit, and the emissive strength (checked)
    if (const Value* ext = m.find("extensions")) {
      r.drop_extensions(m, where, {"KHR_materials_unlit", "KHR_materials_emissive_strength"});
      Value kept;
      kept.type = Value::Type::object;
      for (const auto& [name, v] : ext->members) {
        if (name != "KHR_materials_unlit" && name != "KHR_materials_emissive_strength") continue;
        const Value* es = v.find("emissiveStrength");
        if (!v.is_object() ||
            (name == "KHR_materials_emissive_strength" && es && !(es->is_number() && es->number >= 0))) {
          r.warn(where + ".extensions." + name + " is malformed; left out");
          continue;
        }
        kept.members.emplace_back(name, v);
      }
      if (!kept.members.empty()) g.extensions = json::to_text(kept, "read_gltf");
    }
    g.extras = Reader::extras(m);
    out.push_back(std::move(g));
  }
  return out;
}

// === the skin

/// skins[s]: its joint nodes and inverse bind matrices (identity when absent).
inline void read_skin(Reader& r, long long s, const std::string& from, std::vector<std::size_t>& joints,
                      std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>>& ibm) {
  const Value& sk = r.element("skins", s, from);
  const std::string where = "skins[" + std::to_string(s) + "]";
  const Value* js = sk.find("joints");
  if (!js || !js->is_array() || js->items.empty()) r.error(where, "needs a non-empty array of joints");
  const std::size_t n = r.list("nodes").size();
  joints.clear();
  for (const Value& v : js->items) {
    if (!v.is_number() || v.number != std::floor(v.number) || v.number < 0 || v.number >= double(n))
      r.error(where + ".joints", "an entry that is not a node index below ", n);
    const auto k = static_cast<std::size_t>(v.number);
    if (std::find(joints.begin(), joints.end(), k) != joints.end())
      r.error(where + ".joints", "nodes[", k, "] is listed twice");
    joints.push_back(k);
  }
  ibm.assign(joints.size(), Eigen::Matrix4d::Identity());
  if (sk.find("inverseBindMatrices")) {
    const AccessorData a = r.accessor(r.required_integer(sk, "inverseBindMatrices", where),
                                      where + ".inverseBindMatrices", {"MAT4"}, {5126});
    if (a.count < joints.size())
      r.error(where + ".inverseBindMatrices", "has ", a.count, " matrices for ", joints.size(), " joints");
    for (std::size_t j = 0; j < joints.size(); ++j)
      for (int c = 0; c < 4; ++c)
        for (int k = 0; k < 4; ++k) ibm[j](k, c) = a(j, 4 * c + k);
  }
}

/// The VRM humanoid bone name of each joint node, from VRMC_vrm (VRM 1.0: humanBones is an object
/// of {"node": n}) or VRM (0.x: an array of {"bone", "node"}); malformed entries are ignored.
inline std::vector<std::string> vrm_humanoid(const Reader& r, const std::vector<std::size_t>& joints) {
  std::vector<std::string> out(joints.size());
  const Value* ext = r.doc().find("extensions");
  auto set = [&](const std::string& bone, const Value* node) {
    if (!node || !node->is_number()) return;
    for (std::size_t j = 0; j < joints.size(); ++j)
      if (double(joints[j]) == node->number) out[j] = bone;
  };
  if (!ext) return out;
  if (const Value* v1 = ext->find("VRMC_vrm"))
    if (const Value* h = v1->find("humanoid"))
      if (const Value* hb = h->find("humanBones"))
        for (const auto& [bone, b] : hb->members) set(bone, b.find("node"));
  if (const Value* v0 = ext->find("VRM"))
    if (const Value* h = v0->find("humanoid"))
      if (const Value* hb = h->find("humanBones"))
        for (const Value& b : hb->items)
          if (b.find("bone") && b.find("bone")->is_string()) set(b.find("bone")->string, b.find("node"));
  return out;
}

// === rest transforms and animations

/// A node's own transform as translation, rotation (x y z w) and scale: its TRS, or its matrix
/// decomposed (columns' lengths as the scale, a mirror on x).
inline void node_trs(const Reader& r, const Value& node, const std::string& where, Eigen::Vector3d& t,
                     Eigen::Quaterniond& q, Eigen::Vector3d& s) {
  const Eigen::Matrix4d M = node_matrix(r, node, where);
  t = M.block<3, 1>(0, 3);
  if (!node.find("matrix")) {
    double qq[4] = {0, 0, 0, 1}, ss[3] = {1, 1, 1};
    r.numbers(node, "rotation", where, qq, 4);
    r.numbers(node, "scale", where, ss, 3);
    q = Eigen::Quaterniond(qq[3], qq[0], qq[1], qq[2]).normalized();
    s = Eigen::Vector3d(ss[0], ss[1], ss[2]);
    return;
  }
  Eigen::Matrix3d L = M.block<3, 3>(0, 0);
  for (int c = 0; c < 3; ++c) s[c] = L.col(c).norm();
  if (L.determinant() < 0) s[0] = -s[0];
  for (int c = 0; c < 3; ++c) L.col(c) /= s[c] == 0 ? 1.0 : s[c];
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(L, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d Q = svd.matrixU() * svd.matrixV().transpose();
  if (Q.determinant() < 0) Q = -Q;
  q = Eigen::Quaterniond(Q).normalized();
}

/// The rotation and uniform scale of a linear map (false when it is not one, to 1e-4).
inline bool similarity(const Eigen::Matrix3d& C, Eigen::Quaterniond& q, double& sigma) {
  const double det = C.determinant();
  sigma = std::cbrt(std::abs(det));
  Eigen::Matrix3d Q = sigma > 0 ? Eigen::Matrix3d(C / sigma) : Eigen::Matrix3d::Identity();
  const bool ok = det > 0 && (Q.transpose() * Q - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-4;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(Q, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Q = svd.matrixU() * svd.matrixV().transpose();
  if (Q.determinant() < 0) Q = -Q;
  q = Eigen::Quaterniond(Q).normalized();
  if (!(sigma > 0)) sigma = 1;
  return ok;
}

/// The skin's rest transforms relative to the parent joints, and its clips (channels on joints).
/// A joint's node may sit below non-joint nodes (an armature above the root): their transform C
/// (rotation and uniform scale) is folded in, rotation q -> q_C q, scale s -> sigma_C s,
/// translation t -> C t, for the rest values and the animated ones alike.
inline void read_rig_animations(Reader& r, const NodeTree& tree, chibi::io::GltfSkin& s,
                                std::vector<chibi::io::GltfAnimation>& clips) {
  const auto& nodes = r.list("nodes");
  const std::size_t nj = s.node.size();
  s.translation.resize(static_cast<Eigen::Index>(nj), 3);
  s.rotation.resize(static_cast<Eigen::Index>(nj), 4);
  s.scale.resize(static_cast<Eigen::Index>(nj), 3);
  std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>> fold(nj);  // C per joint
  std::vector<Eigen::Quaterniond, Eigen::aligned_allocator<Eigen::Quaterniond>> fold_q(nj,
                                                                                       Eigen::Quaterniond::Identity());
  std::vector<double> fold_sigma(nj, 1.0);
  std::vector<char> animatable(nj, 1);
  for (std::size_t j = 0; j < nj; ++j) {
    const auto node = static_cast<std::size_t>(s.node[j]);
    const std::string where = "nodes[" + std::to_string(node) + "]";
    Eigen::Vector3d t, sc;
    Eigen::Quaterniond q;
    node_trs(r, nodes[node], where, t, q, sc);
    // C: from the parent joint's frame (the world for the root) to the node's parent's frame
    const long long pn = tree.parent[node];
    const Eigen::Matrix4d above = pn < 0 ? Eigen::Matrix4d::Identity() : tree.world[static_cast<std::size_t>(pn)];
    const int pj = s.parent[j];
    const Eigen::Matrix4d C =
        pj < 0 ? above
               : Eigen::Matrix4d(tree.world[static_cast<std::size_t>(s.node[static_cast<std::size_t>(pj)])].inverse() *
                                 above);
    fold[j] = C.allFinite() ? C : Eigen::Matrix4d::Identity();  // a parent joint scaled to 0: no fold
    if (!C.allFinite() || !similarity(C.block<3, 3>(0, 0), fold_q[j], fold_sigma[j])) {
      r.warn(where +
             ": the nodes above it (up to its parent joint) are not a rotation and a uniform scale; its "
             "rest rotation is approximated and its animations are left out");
      animatable[j] = 0;
    }
    const Eigen::Quaterniond rq = (fold_q[j] * q).normalized();
    s.translation.row(static_cast<Eigen::Index>(j)) =
        (fold[j].block<3, 3>(0, 0) * t + fold[j].block<3, 1>(0, 3)).transpose();
    s.rotation.row(static_cast<Eigen::Index>(j)) << rq.x(), rq.y(), rq.z(), rq.w();
    s.scale.row(static_cast<Eigen::Index>(j)) = (fold_sigma[j] * sc).transpose();
  }
  const auto& anims = r.list("animations");
  for (std::size_t a = 0; a < anims.size(); ++a) {
    const std::string where = "animations[" + std::to_string(a) + "]";
    chibi::io::GltfAnimation clip;
    try {
      const Value& an = r.element("animations", static_cast<long long>(a), "animations");
      clip.name = r.string(an, "name", where);
      const Value* chs = an.find("channels");
      const Value* sms = an.find("samplers");
      if (!chs || !chs->is_array() || !sms || !sms->is_array()) r.error(where, "needs arrays of channels and samplers");
      for (std::size_t c = 0; c < chs->items.size(); ++c) {
        const std::string cw = where + ".channels[" + std::to_string(c) + "]";
        const Value& ch = chs->items[c];
        if (!ch.is_object() || !ch.find("target") || !ch.find("target")->is_object()) r.error(cw, "needs a target");
        const Value& target = *ch.find("target");
        const std::string path = r.string(target, "path", cw + ".target");
        const long long node = r.integer(target, "node", cw + ".target");
        if (path != "translation" && path != "rotation" && path != "scale") {
          r.warn(cw + " animates '" + path.substr(0, 20) + "'; left out (joint transforms only)");
          continue;
        }
        const auto it = std::find(s.node.begin(), s.node.end(), static_cast<int>(node));
        if (node < 0 || it == s.node.end()) {
          r.warn(cw + " animates nodes[" + std::to_string(node) + "], which is not a joint of the skin; left out");
          continue;
        }
        const auto j = static_cast<std::size_t>(it - s.node.begin());
        if (!animatable[j]) continue;
        const long long si = r.required_integer(ch, "sampler", cw);
        if (si >= static_cast<long long>(sms->items.size()) || !sms->items[static_cast<std::size_t>(si)].is_object())
          r.error(cw + ".sampler", "refers to sampler ", si, " but the animation has ", sms->items.size());
        const Value& sm = sms->items[static_cast<std::size_t>(si)];
        const std::string sw = where + ".samplers[" + std::to_string(si) + "]";
        chibi::io::GltfChannel out;
        out.joint = static_cast<int>(j);
        out.path = path;
        out.interpolation = r.string(sm, "interpolation", sw, "LINEAR");
        if (out.interpolation != "LINEAR" && out.interpolation != "STEP" && out.interpolation != "CUBICSPLINE")
          r.error(sw + ".interpolation", "'", out.interpolation.substr(0, 20), "' is not LINEAR, STEP or CUBICSPLINE");
        const AccessorData in = r.accessor(r.required_integer(sm, "input", sw), sw + ".input", {"SCALAR"}, {5126});
        const bool rot = path == "rotation";
        const AccessorData ov = r.accessor(
            r.required_integer(sm, "output", sw), sw + ".output", {rot ? "VEC4" : "VEC3"},
            rot ? std::initializer_list<int>{5126, 5120, 5121, 5122, 5123} : std::initializer_list<int>{5126});
        const bool cubic = out.interpolation == "CUBICSPLINE";
        if (ov.count != (cubic ? 3 : 1) * in.count)
          r.error(sw + ".output", "has ", ov.count, " elements for ", in.count, " key times (", out.interpolation, ")");
        if (cubic && in.count < 2) r.error(sw, "a CUBICSPLINE sampler needs 2 keys at least");
        for (std::size_t k = 0; k < in.count; ++k) {
          if (k && !(in.values[k] > in.values[k - 1])) r.error(sw + ".input", "the key times do not increase at ", k);
          out.times.push_back(in.values[k]);
        }
        const int nc = rot ? 4 : 3;
        out.values.resize(static_cast<Eigen::Index>(ov.count), nc);
        for (std::size_t e = 0; e < ov.count; ++e) {
          const bool value = !cubic || e % 3 == 1;  // a key's value, not a tangent
          const auto row = static_cast<Eigen::Index>(e);
          if (rot) {
            Eigen::Quaterniond q(ov(e, 3), ov(e, 0), ov(e, 1), ov(e, 2));
            if (value && !cubic) {
              if (!(q.norm() > 0)) r.error(sw + ".output", "a zero quaternion at ", e);
              q.normalize();
            }
            q = fold_q[j] * q;
            out.values.row(row) << q.x(), q.y(), q.z(), q.w();
          } else {
            const Eigen::Vector3d v(ov(e, 0), ov(e, 1), ov(e, 2));
            Eigen::Vector3d y;
            if (path == "scale")
              y = fold_sigma[j] * v;
            else
              y = fold[j].block<3, 3>(0, 0) * v +
                  (value ? Eigen::Vector3d(fold[j].block<3, 1>(0, 3)) : Eigen::Vector3d::Zero());
            out.values.row(row) = y.transpose();
          }
        }
        const bool twice =
            std::any_of(clip.channels.begin(), clip.channels.end(),
                        [&](const chibi::io::GltfChannel& o) { return o.joint == out.joint && o.path == out.path; });
        if (twice) {
          r.warn(cw + " animates the " + path + " of nodes[" + std::to_string(node) + "] a second time; left out");
          continue;
        }
        clip.channels.push_back(std::move(out));
      }
    } catch (const Error& e) {
      if (e.code() != ErrorCode::parse_error && e.code() != ErrorCode::unsupported) throw;
      r.warn(where + " is left out: " + e.what());
      continue;
    }
    if (!clip.channels.empty()) clips.push_back(std::move(clip));
  }
}

// === the model

/// Reads the default scene into m: every triangle primitive of every mesh node, transformed to
/// the world, welded into one surface; materials; the skin when every primitive has the same one.
inline void read_model(Reader& r, chibi::io::GltfModel& m) {
  const NodeTree tree = node_tree(r);
  const std::vector<std::size_t> order = scene_nodes(r, tree);
  Welder weld;
  std::vector<int> F, corner_uv, triangle_primitive;
  std::vector<double> uvs;
  std::vector<std::vector<std::pair<int, double>>> vertex_weights;  // per welded vertex: (joint, weight)
  // the skins: every skinned primitive's skin, merged over the union of their joints (a body and
  // its clothes skinned to one armature by skins of their own); `joints` the union's nodes in
  // order of first use, `joint_ibm` their inverse bind matrices
  bool skinned_any = false, static_any = false, morph_warned = false, posed_warned = false;
  std::vector<long long> skins_used;
  std::vector<std::size_t> joints;
  std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>> ibm, joint_ibm;
  std::string merge_refused;  // why the skins cannot be one (inverse bind matrices that disagree)
  std::size_t degenerate = 0;
  const auto& nodes = r.list("nodes");
  for (const std::size_t node : order) {
    const Value& nd = nodes[node];
    const std::string nwhere = "nodes[" + std::to_string(node) + "]";
    const long long mesh = r.integer(nd, "mesh", nwhere);
    if (mesh < 0) continue;
    const long long node_skin = r.integer(nd, "skin", nwhere);
    const Value& me = r.element("meshes", mesh, nwhere + ".mesh");
    const std::string mwhere = "meshes[" + std::to_string(mesh) + "]";
    const Value* prims = me.find("primitives");
    if (!prims || !prims->is_array()) r.error(mwhere, "needs an array of primitives");
    r.drop_extensions(nd, nwhere);
    r.drop_extensions(me, mwhere);
    // the skin's joint matrices (world x inverse bind), for the vertices' positions as posed
    std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>> joint_matrix;
    std::vector<int> to_union;  // this skin's joint k is joints[to_union[k]]
    bool bind_pose = false;
    Eigen::Matrix4d bind_matrix = tree.world[node];
    if (node_skin >= 0) {
      std::vector<std::size_t> js;
      read_skin(r, node_skin, nwhere + ".skin", js, ibm);
      for (std::size_t j = 0; j < js.size(); ++j) joint_matrix.push_back(tree.world[js[j]] * ibm[j]);
      for (std::size_t j = 0; j < js.size(); ++j) {
        const auto it = std::find(joints.begin(), joints.end(), js[j]);
        to_union.push_back(static_cast<int>(it - joints.begin()));
        if (it == joints.end()) {
          joints.push_back(js[j]);
          joint_ibm.push_back(ibm[j]);
          continue;
        }
        const Eigen::Matrix4d& other = joint_ibm[static_cast<std::size_t>(it - joints.begin())];
        const double d = (ibm[j] - other).cwiseAbs().maxCoeff();
        if (d > 1e-4 * std::max(1.0, other.cwiseAbs().maxCoeff()) && merge_refused.empty())
          merge_refused = "skins[" + std::to_string(node_skin) + "] gives nodes[" + std::to_string(js[j]) + "] '" +
                          r.string(nodes[js[j]], "name", "nodes[" + std::to_string(js[j]) + "]").substr(0, 60) +
                          "' an inverse bind matrix " + std::to_string(d) + " away from an earlier skin's";
      }
      // in the bind pose every joint matrix is one rigid transform: the mesh node's (as most
      // exporters write it) or another; then it is applied as such, not blended (no rounding)
      auto same = [](const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
        return (a - b).cwiseAbs().maxCoeff() <= 1e-5 * std::max(1.0, b.cwiseAbs().maxCoeff());
      };
      const Eigen::Matrix4d common = same(joint_matrix[0], tree.world[node]) ? tree.world[node] : joint_matrix[0];
      bind_pose = std::all_of(joint_matrix.begin(), joint_matrix.end(),
                              [&](const Eigen::Matrix4d& J) { return same(J, common); });
      if (bind_pose) bind_matrix = common;
      if (!bind_pose && !posed_warned) {
        r.warn(nwhere + ": the skin is not in its bind pose; the mesh is read as the nodes pose it");
        posed_warned = true;
      }
    }
    for (std::size_t p = 0; p < prims->items.size(); ++p) {
      const Value& prim = prims->items[p];
      const std::string pwhere = mwhere + ".primitives[" + std::to_string(p) + "]";
      if (!prim.is_object()) r.error(pwhere, "expected an object");
      const long long mode = r.integer(prim, "mode", pwhere, 4);
      if (mode != 4) {
        r.warn(pwhere + " is left out: mode " + std::to_string(mode) + " is not triangles (4)");
        continue;
      }
      r.drop_extensions(prim, pwhere);
      const Value* attrs = prim.find("attributes");
      if (!attrs || !attrs->is_object()) r.error(pwhere, "needs an attributes object");
      if (!attrs->find("POSITION")) {
        r.warn(pwhere + " is left out: it has no POSITION");
        continue;
      }
      if (prim.find("targets") && !morph_warned) {
        r.warn(pwhere + " has morph targets; they are left out (the base shape is read)");
        morph_warned = true;
      }
      const std::string awhere = pwhere + ".attributes";
      const AccessorData P = r.accessor(r.integer(*attrs, "POSITION", awhere), awhere + ".POSITION", {"VEC3"});
      const std::size_t nv = P.count;
      std::vector<std::uint32_t> I;
      if (prim.find("indices")) {
        const AccessorData ia =
            r.accessor(r.integer(prim, "indices", pwhere), pwhere + ".indices", {"SCALAR"}, {5121, 5123, 5125});
        I.resize(ia.count);
        for (std::size_t k = 0; k < ia.count; ++k) {
          if (ia.values[k] >= double(nv))
            r.error(pwhere + ".indices", "index ", ia.values[k], " at ", k, " but POSITION has ", nv, " vertices");
          I[k] = static_cast<std::uint32_t>(ia.values[k]);
        }
      } else {
        I.resize(nv);
        for (std::size_t k = 0; k < nv; ++k) I[k] = static_cast<std::uint32_t>(k);
      }
      if (I.size() % 3)
        r.error(pwhere, I.size(), prim.find("indices") ? " indices" : " vertices", " are not a multiple of 3");
      AccessorData U;
      if (attrs->find("TEXCOORD_0")) {
        U = r.accessor(r.integer(*attrs, "TEXCOORD_0", awhere), awhere + ".TEXCOORD_0", {"VEC2"}, {5126, 5121, 5123});
        if (U.count != nv) r.error(awhere + ".TEXCOORD_0", "has ", U.count, " elements but POSITION has ", nv);
      }
      // the influences of a skinned primitive: JOINTS_n / WEIGHTS_n pairs
      std::vector<std::vector<std::pair<int, double>>> influences;
      const bool skinned = node_skin >= 0 && attrs->find("JOINTS_0") && attrs->find("WEIGHTS_0");
      if (node_skin >= 0 && !skinned) r.warn(pwhere + " is in a skinned node but has no JOINTS_0 / WEIGHTS_0");
      if (skinned) {
        influences.resize(nv);
        for (int set = 0;; ++set) {
          const std::string jn = "JOINTS_" + std::to_string(set), wn = "WEIGHTS_" + std::to_string(set);
          if (!attrs->find(jn) || !attrs->find(wn)) break;
          const AccessorData J =
              r.accessor(r.integer(*attrs, jn.c_str(), awhere), awhere + "." + jn, {"VEC4"}, {5121, 5123});
          const AccessorData W =
              r.accessor(r.integer(*attrs, wn.c_str(), awhere), awhere + "." + wn, {"VEC4"}, {5126, 5121, 5123});
          if (J.count != nv || W.count != nv)
            r.error(awhere + "." + jn, "has ", J.count, " and ", wn, " ", W.count, " elements but POSITION has ", nv);
          for (std::size_t v = 0; v < nv; ++v)
            for (int k = 0; k < 4; ++k) {
              const double w = W(v, k);
              if (w < 0) r.error(awhere + "." + wn, "a negative weight at vertex ", v);
              if (!(w > 0)) continue;
              if (J(v, k) >= double(joint_matrix.size()))
                r.error(awhere + "." + jn, "joint ", J(v, k), " at vertex ", v, " but the skin has ",
                        joint_matrix.size(), " joints");
              influences[v].emplace_back(static_cast<int>(J(v, k)), w);
            }
        }
      }
      // === positions in the world (skinned: as posed by the nodes), welded
      const Eigen::Matrix4d& M = skinned ? bind_matrix : tree.world[node];
      std::vector<int> global(nv);
      for (std::size_t v = 0; v < nv; ++v) {
        const Eigen::Vector4d x(P(v, 0), P(v, 1), P(v, 2), 1.0);
        Eigen::Vector4d y = M * x;
        if (skinned && !bind_pose) {
          double sum = 0;
          Eigen::Vector4d acc = Eigen::Vector4d::Zero();
          for (const auto& [j, w] : influences[v]) {
            acc += w * (joint_matrix[static_cast<std::size_t>(j)] * x);
            sum += w;
          }
          if (sum > 0) y = acc / sum;
        }
        if (!y.allFinite()) r.error(awhere + ".POSITION", "vertex ", v, " is not finite in the world");
        const std::size_t before = weld.positions.size() / 3;
        global[v] = weld.add(y.head<3>());
        if (static_cast<std::size_t>(global[v]) == before) {
          vertex_weights.emplace_back();
          if (skinned)  // this skin's joints -> the union's
            for (const auto& [j, w] : influences[v])
              vertex_weights.back().emplace_back(to_union[static_cast<std::size_t>(j)], w);
        }
      }
      // === triangles (a mirroring transform turns the winding), UVs per corner
      const bool flip = (!skinned || bind_pose) && M.block<3, 3>(0, 0).determinant() < 0;
      const int uv_base = static_cast<int>(uvs.size() / 2);
      if (U.count)
        for (std::size_t v = 0; v < nv; ++v) {
          uvs.push_back(U(v, 0));
          uvs.push_back(1.0 - U(v, 1));  // glTF's v runs down the image, OBJ's up
        }
      const int prim_index = static_cast<int>(m.primitives.size());
      m.primitives.push_back({static_cast<int>(node), static_cast<int>(mesh), static_cast<int>(p),
                              static_cast<int>(r.integer(prim, "material", pwhere))});
      if (m.primitives.back().material >= static_cast<int>(r.list("materials").size()))
        r.error(pwhere + ".material", "refers to materials[", m.primitives.back().material, "] but the file has ",
                r.list("materials").size(), " materials");
      // extras: the first mesh node's, mesh's and primitive's of each material (the output has one
      // mesh node, one mesh and one primitive per material)
      if (prim_index == 0) {
        m.extras.mesh_node = Reader::extras(nd);
        m.extras.mesh = Reader::extras(me);
      }
      if (!m.extras.primitive.count(m.primitives.back().material)) {
        std::string e = Reader::extras(prim);
        if (!e.empty()) m.extras.primitive[m.primitives.back().material] = std::move(e);
      }
      for (std::size_t t = 0; t + 2 < I.size(); t += 3) {
        std::uint32_t c[3] = {I[t], I[t + 1], I[t + 2]};
        if (flip) std::swap(c[1], c[2]);
        const int a = global[c[0]], b = global[c[1]], d = global[c[2]];
        if (a == b || b == d || a == d) {
          ++degenerate;
          continue;
        }
        for (const std::uint32_t k : c) {
          F.push_back(global[k]);
          corner_uv.push_back(U.count ? uv_base + static_cast<int>(k) : -1);
        }
        triangle_primitive.push_back(prim_index);
      }
      // every primitive skinned (by one skin or several over one joint tree), or none used
      skinned_any = skinned_any || skinned;
      static_any = static_any || !skinned;
      if (skinned && std::find(skins_used.begin(), skins_used.end(), node_skin) == skins_used.end())
        skins_used.push_back(node_skin);
    }
  }
  if (F.empty()) r.error("the default scene", "has no triangles (no mesh primitive in triangles mode with POSITION)");
  if (degenerate) r.warn(std::to_string(degenerate) + " triangle(s) with two corners at one position are left out");
  // === the outputs
  const auto nv = static_cast<Eigen::Index>(weld.positions.size() / 3);
  m.V = Eigen::Map<const Positions<double>>(weld.positions.data(), nv, 3);
  m.F = Eigen::Map<const Triangles>(F.data(), static_cast<Eigen::Index>(F.size() / 3), 3);
  m.triangle_primitive = std::move(triangle_primitive);
  m.surface.materials = read_materials(r);
  if (!m.surface.materials.empty()) {
    m.surface.triangle_material.resize(m.triangle_primitive.size());
    for (std::size_t f = 0; f < m.triangle_primitive.size(); ++f)
      m.surface.triangle_material[f] = m.primitives[static_cast<std::size_t>(m.triangle_primitive[f])].material;
  }
  if (!uvs.empty()) {
    m.surface.UV = Eigen::Map<const chibi::io::TexCoords>(uvs.data(), static_cast<Eigen::Index>(uvs.size() / 2), 2);
    m.surface.corner_uv = std::move(corner_uv);
  }
  // === the skin: one, or several merged when they agree and make one joint tree
  bool use_skin = skinned_any;
  if (skinned_any && static_any) {
    r.warn("some primitives have a skin and some none; the skin is not used");
    use_skin = false;
  }
  std::vector<int> joint_parent;  // the nearest ancestor node that is a joint, as an index into joints
  for (const std::size_t jn : joints) {
    long long p = tree.parent[jn];
    while (p >= 0 && std::find(joints.begin(), joints.end(), static_cast<std::size_t>(p)) == joints.end())
      p = tree.parent[static_cast<std::size_t>(p)];
    joint_parent.push_back(
        p < 0
            ? -1
            : static_cast<int>(std::find(joints.begin(), joints.end(), static_cast<std::size_t>(p)) - joints.begin()));
  }
  if (use_skin && skins_used.size() > 1) {
    std::string list;
    for (const long long k : skins_used) list += (list.empty() ? "skins[" : ", skins[") + std::to_string(k) + "]";
    const auto roots = std::count(joint_parent.begin(), joint_parent.end(), -1);
    if (!merge_refused.empty() || roots != 1) {
      r.warn(
          "the primitives' skins (" + list + ") cannot be merged into one: " +
          (merge_refused.empty() ? "their joints make " + std::to_string(roots) + " trees, not one" : merge_refused) +
          "; the skin is not used");
      use_skin = false;
    }
  }
  if (!use_skin && !r.list("animations").empty())
    r.warn("the animations are left out: the file has no skin chibi uses");
  if (use_skin) {
    chibi::io::GltfSkin s;
    s.node.assign(joints.begin(), joints.end());
    s.parent = joint_parent;
    r.drop_extensions(r.element("skins", skins_used[0], "the skin"), "skins[" + std::to_string(skins_used[0]) + "]");
    m.extras.skin = Reader::extras(r.element("skins", skins_used[0], "the skin"));
    bool any_extras = false;
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const std::string jw = "nodes[" + std::to_string(joints[j]) + "]";
      r.drop_extensions(nodes[joints[j]], jw);
      s.extras.push_back(Reader::extras(nodes[joints[j]]));
      any_extras = any_extras || !s.extras.back().empty();
    }
    if (!any_extras) s.extras.clear();
    for (std::size_t j = 0; j < joints.size(); ++j) {
      std::string name = r.string(nodes[joints[j]], "name", "nodes[" + std::to_string(joints[j]) + "]");
      s.names.push_back(name.empty() ? "node" + std::to_string(joints[j]) : name);
    }
    s.positions.resize(static_cast<Eigen::Index>(joints.size()), 3);
    for (std::size_t j = 0; j < joints.size(); ++j)
      s.positions.row(static_cast<Eigen::Index>(j)) = tree.world[joints[j]].block<3, 1>(0, 3).transpose();
    s.W = Eigen::MatrixXd::Zero(nv, static_cast<Eigen::Index>(joints.size()));
    for (Eigen::Index v = 0; v < nv; ++v) {
      double sum = 0;
      for (const auto& [j, w] : vertex_weights[static_cast<std::size_t>(v)]) sum += w;
      for (const auto& [j, w] : vertex_weights[static_cast<std::size_t>(v)]) s.W(v, j) += w / sum;
    }
    s.humanoid = vrm_humanoid(r, joints);
    read_rig_animations(r, tree, s, m.animations);
    m.skin = std::move(s);
  }
  // === what the rest of the file carries: extras; the extensions chibi cannot carry, named
  const Value* asset = r.doc().find("asset");
  m.extras.asset = Reader::extras(*asset);
  r.drop_extensions(*asset, "asset");
  if (!r.list("scenes").empty()) {
    const long long sc = r.integer(r.doc(), "scene", "the file", 0);
    m.extras.scene = Reader::extras(r.element("scenes", sc, "scene"));
    r.drop_extensions(r.element("scenes", sc, "scene"), "scenes[" + std::to_string(sc) + "]");
  }
  r.drop_extensions(r.doc(), "the file");
  for (const Value& e : r.list("extensionsRequired")) m.extensions_required.push_back(e.string);
  r.flush_extensions();
}

}  // namespace chibi::detail::io::gltf
