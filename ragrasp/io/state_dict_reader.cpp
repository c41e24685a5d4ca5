#include "ragrasp/io/state_dict_reader.h"

#include <caffe2/serialize/inline_container.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <unordered_map>
#include <variant>

// Storage records become tensor memory byte for byte, which is only right on a little-endian host.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "state_dict_reader needs a little-endian host");

namespace ragrasp {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& problem) {
  throw std::runtime_error(path + ": " + problem);
}

std::string hex_byte(uint8_t b) {
  const char* digits = "0123456789abcdef";
  return {digits[b >> 4], digits[b & 15]};
}

// The values a state-dict pickle can build. Containers are shared because the pickle memo hands out
// references: a dict is memoized when created and filled afterwards.
struct Tuple;
struct List;
struct Dict;
struct Global;
struct Object;
struct StorageRef;
struct TensorRef;
using Value = std::variant<std::monostate, bool, int64_t, double, std::string, std::shared_ptr<Tuple>,
                           std::shared_ptr<List>, std::shared_ptr<Dict>, std::shared_ptr<Global>,
                           std::shared_ptr<Object>, std::shared_ptr<StorageRef>, std::shared_ptr<TensorRef>>;

struct Tuple {
  std::vector<Value> items;
};
struct List {
  std::vector<Value> items;
};
struct Dict {
  std::vector<std::pair<Value, Value>> items;  // insertion order, as Python keeps it
  std::map<std::string, size_t> index;         // str and int keys -> position, so SETITEM can overwrite
  std::shared_ptr<Dict> metadata;              // the `_metadata` attribute set by BUILD, if any
};
struct Global {
  std::string module, name;
  std::string qualified() const { return module + "." + name; }
};
// Any other object (a pickled nn.Module, a set, ...): only its class is kept, for error messages.
struct Object {
  std::string class_name;
};
struct StorageRef {
  std::string key;  // the record data/<key>
  torch::ScalarType dtype;
  int64_t numel;
};
struct TensorRef {
  std::shared_ptr<StorageRef> storage;
  int64_t offset;
  std::vector<int64_t> sizes, strides;
  bool requires_grad;
};

// What a value is, with its article, for error messages ("an int", "a pickled X object").
std::string describe(const Value& v) {
  switch (v.index()) {
    case 0: return "None";
    case 1: return "a bool";
    case 2: return "an int";
    case 3: return "a float";
    case 4: return "a str";
    case 5: return "a tuple";
    case 6: return "a list";
    case 7: return "a dict";
    case 8: return "the global " + std::get<std::shared_ptr<Global>>(v)->qualified();
    case 9: return "a pickled " + std::get<std::shared_ptr<Object>>(v)->class_name + " object";
    case 10: return "a storage";
    default: return "a tensor";
  }
}

// Dict index key: str and int keys are the only ones a state dict or a training checkpoint uses.
bool index_key(const Value& key, std::string& out) {
  if (auto s = std::get_if<std::string>(&key)) {
    out = "s" + *s;
    return true;
  }
  if (auto i = std::get_if<int64_t>(&key)) {
    out = "i" + std::to_string(*i);
    return true;
  }
  return false;
}

void dict_set(Dict& d, Value key, Value value) {
  std::string k;
  if (index_key(key, k)) {
    auto [it, inserted] = d.index.emplace(k, d.items.size());
    if (!inserted) {
      d.items[it->second].second = std::move(value);
      return;
    }
  }
  d.items.emplace_back(std::move(key), std::move(value));
}

const Value* dict_get(const Dict& d, const std::string& key) {
  auto it = d.index.find("s" + key);
  return it == d.index.end() ? nullptr : &d.items[it->second].second;
}

const char* opcode_name(uint8_t op) {
  static const std::unordered_map<uint8_t, const char*> names = {{'(', "MARK"},
                                                                 {'.', "STOP"},
                                                                 {'0', "POP"},
                                                                 {'1', "POP_MARK"},
                                                                 {'2', "DUP"},
                                                                 {'F', "FLOAT"},
                                                                 {'I', "INT"},
                                                                 {'J', "BININT"},
                                                                 {'K', "BININT1"},
                                                                 {'L', "LONG"},
                                                                 {'M', "BININT2"},
                                                                 {'N', "NONE"},
                                                                 {'P', "PERSID"},
                                                                 {'Q', "BINPERSID"},
                                                                 {'R', "REDUCE"},
                                                                 {'S', "STRING"},
                                                                 {'T', "BINSTRING"},
                                                                 {'U', "SHORT_BINSTRING"},
                                                                 {'V', "UNICODE"},
                                                                 {'X', "BINUNICODE"},
                                                                 {'a', "APPEND"},
                                                                 {'b', "BUILD"},
                                                                 {'c', "GLOBAL"},
                                                                 {'d', "DICT"},
                                                                 {'}', "EMPTY_DICT"},
                                                                 {'e', "APPENDS"},
                                                                 {'g', "GET"},
                                                                 {'h', "BINGET"},
                                                                 {'i', "INST"},
                                                                 {'j', "LONG_BINGET"},
                                                                 {'l', "LIST"},
                                                                 {']', "EMPTY_LIST"},
                                                                 {'o', "OBJ"},
                                                                 {'p', "PUT"},
                                                                 {'q', "BINPUT"},
                                                                 {'r', "LONG_BINPUT"},
                                                                 {'s', "SETITEM"},
                                                                 {'t', "TUPLE"},
                                                                 {')', "EMPTY_TUPLE"},
                                                                 {'u', "SETITEMS"},
                                                                 {'G', "BINFLOAT"},
                                                                 {'B', "BINBYTES"},
                                                                 {'C', "SHORT_BINBYTES"},
                                                                 {0x80, "PROTO"},
                                                                 {0x81, "NEWOBJ"},
                                                                 {0x82, "EXT1"},
                                                                 {0x83, "EXT2"},
                                                                 {0x84, "EXT4"},
                                                                 {0x85, "TUPLE1"},
                                                                 {0x86, "TUPLE2"},
                                                                 {0x87, "TUPLE3"},
                                                                 {0x88, "NEWTRUE"},
                                                                 {0x89, "NEWFALSE"},
                                                                 {0x8a, "LONG1"},
                                                                 {0x8b, "LONG4"},
                                                                 {0x8c, "SHORT_BINUNICODE"},
                                                                 {0x8d, "BINUNICODE8"},
                                                                 {0x8e, "BINBYTES8"},
                                                                 {0x8f, "EMPTY_SET"},
                                                                 {0x90, "ADDITEMS"},
                                                                 {0x91, "FROZENSET"},
                                                                 {0x92, "NEWOBJ_EX"},
                                                                 {0x93, "STACK_GLOBAL"},
                                                                 {0x94, "MEMOIZE"},
                                                                 {0x95, "FRAME"},
                                                                 {0x96, "BYTEARRAY8"},
                                                                 {0x97, "NEXT_BUFFER"},
                                                                 {0x98, "READONLY_BUFFER"}};
  auto it = names.find(op);
  return it == names.end() ? "not a pickle opcode" : it->second;
}

bool storage_dtype(const std::string& name, torch::ScalarType& dtype) {
  static const std::map<std::string, torch::ScalarType> types = {
      {"FloatStorage", torch::kFloat},   {"HalfStorage", torch::kHalf}, {"BFloat16Storage", torch::kBFloat16},
      {"DoubleStorage", torch::kDouble}, {"LongStorage", torch::kLong}, {"IntStorage", torch::kInt},
      {"ShortStorage", torch::kShort},   {"CharStorage", torch::kChar}, {"ByteStorage", torch::kByte},
      {"BoolStorage", torch::kBool}};
  auto it = types.find(name);
  if (it == types.end()) return false;
  dtype = it->second;
  return true;
}

// Interprets the subset of pickle (protocols 2 to 5) that torch.save writes for state dicts and
// training checkpoints. Every read is bounds-checked, so a damaged data.pkl gives an error, not a crash.
class Unpickler {
 public:
  Unpickler(const std::string& path, const uint8_t* data, size_t size) : path_(path), data_(data), size_(size) {}

  Value run() {
    while (true) {
      op_pos_ = pos_;
      const uint8_t op = read_u8();
      switch (op) {
        case 0x80: {  // PROTO
          const uint8_t proto = read_u8();
          if (proto > 5) error("unsupported pickle protocol " + std::to_string(proto));
          break;
        }
        case 0x95: read(8); break;  // FRAME: a length hint only
        case '.': return pop();     // STOP
        case '(': marks_.push_back(stack_.size()); break;
        case 'N': stack_.emplace_back(); break;
        case 0x88: stack_.emplace_back(true); break;
        case 0x89: stack_.emplace_back(false); break;
        case 'K': stack_.emplace_back(int64_t{read_u8()}); break;
        case 'M': stack_.emplace_back(static_cast<int64_t>(read_le(2))); break;
        case 'J': stack_.emplace_back(int64_t{static_cast<int32_t>(read_le(4))}); break;
        case 0x8a: stack_.emplace_back(read_long1()); break;
        case 'G': {  // BINFLOAT: big-endian IEEE double
          const uint8_t* p = read(8);
          uint64_t bits = 0;
          for (int i = 0; i < 8; ++i) bits = bits << 8 | p[i];
          double d;
          std::memcpy(&d, &bits, sizeof d);
          stack_.emplace_back(d);
          break;
        }
        case 'X': stack_.emplace_back(read_string(read_le(4))); break;
        case 0x8c: stack_.emplace_back(read_string(read_u8())); break;
        case ')': stack_.emplace_back(std::make_shared<Tuple>()); break;
        case 't': stack_.emplace_back(std::make_shared<Tuple>(Tuple{pop_mark()})); break;
        case 0x85:
        case 0x86:
        case 0x87: {  // TUPLE1..3
          auto t = std::make_shared<Tuple>();
          t->items.resize(op - 0x84);
          for (size_t i = t->items.size(); i-- > 0;) t->items[i] = pop();
          stack_.emplace_back(std::move(t));
          break;
        }
        case ']': stack_.emplace_back(std::make_shared<List>()); break;
        case 'a': {
          Value v = pop();
          top_list().items.push_back(std::move(v));
          break;
        }
        case 'e': {
          std::vector<Value> items = pop_mark();
          auto& list = top_list().items;
          list.insert(list.end(), std::make_move_iterator(items.begin()), std::make_move_iterator(items.end()));
          break;
        }
        case '}': stack_.emplace_back(std::make_shared<Dict>()); break;
        case 's': {
          Value value = pop();
          Value key = pop();
          dict_set(top_dict(), std::move(key), std::move(value));
          break;
        }
        case 'u': {
          std::vector<Value> items = pop_mark();
          if (items.size() % 2 != 0) error("SETITEMS with an odd number of items");
          Dict& d = top_dict();
          for (size_t i = 0; i < items.size(); i += 2) dict_set(d, std::move(items[i]), std::move(items[i + 1]));
          break;
        }
        case 0x8f: stack_.emplace_back(std::make_shared<Object>(Object{"builtins.set"})); break;  // EMPTY_SET
        case 0x90:                                                                                // ADDITEMS
          pop_mark();
          if (!std::holds_alternative<std::shared_ptr<Object>>(top())) error("ADDITEMS on " + describe(top()));
          break;
        case 'c': {
          std::string module = read_line();
          std::string name = read_line();
          stack_.emplace_back(std::make_shared<Global>(Global{std::move(module), std::move(name)}));
          break;
        }
        case 0x93: {  // STACK_GLOBAL
          std::string name = pop_string();
          std::string module = pop_string();
          stack_.emplace_back(std::make_shared<Global>(Global{std::move(module), std::move(name)}));
          break;
        }
        case 'Q': stack_.push_back(persistent_load(pop())); break;
        case 'R': {
          Value args = pop();
          Value callable = pop();
          stack_.push_back(reduce(callable, args));
          break;
        }
        case 0x81: {  // NEWOBJ: cls.__new__(cls, *args)
          pop();
          const Value cls = pop();
          auto g = std::get_if<std::shared_ptr<Global>>(&cls);
          if (!g) error("NEWOBJ on " + describe(cls));
          stack_.emplace_back(std::make_shared<Object>(Object{(*g)->qualified()}));
          break;
        }
        case 'b': build(pop()); break;
        case 'q': memo_put(read_u8()); break;
        case 'r': memo_put(static_cast<uint32_t>(read_le(4))); break;
        case 0x94: memo_put(static_cast<uint32_t>(memo_.size())); break;  // MEMOIZE
        case 'h': memo_get(read_u8()); break;
        case 'j': memo_get(static_cast<uint32_t>(read_le(4))); break;
        default: error(std::string("unsupported pickle opcode ") + opcode_name(op) + " (0x" + hex_byte(op) + ")");
      }
    }
  }

 private:
  [[noreturn]] void error(const std::string& problem) const {
    fail(path_, "data.pkl: " + problem + " at offset " + std::to_string(op_pos_));
  }

  const uint8_t* read(size_t n) {
    if (n > size_ - pos_) error("ends early (truncated or corrupt)");
    const uint8_t* p = data_ + pos_;
    pos_ += n;
    return p;
  }
  uint8_t read_u8() { return *read(1); }
  uint64_t read_le(int n) {
    const uint8_t* p = read(n);
    uint64_t v = 0;
    for (int i = n; i-- > 0;) v = v << 8 | p[i];
    return v;
  }
  int64_t read_long1() {  // little-endian two's complement of n bytes
    const uint8_t n = read_u8();
    if (n > 8) error("integer of " + std::to_string(n) + " bytes does not fit 64 bits");
    if (n == 0) return 0;
    uint64_t v = read_le(n);
    if (n < 8 && (v >> (8 * n - 1)) & 1) v |= ~uint64_t{0} << (8 * n);
    return static_cast<int64_t>(v);
  }
  std::string read_string(uint64_t n) {
    const uint8_t* p = read(n);
    return std::string(reinterpret_cast<const char*>(p), n);
  }
  std::string read_line() {
    const void* nl = std::memchr(data_ + pos_, '\n', size_ - pos_);
    if (!nl) error("GLOBAL name without end of line (truncated or corrupt)");
    std::string s = read_string(static_cast<const uint8_t*>(nl) - (data_ + pos_));
    ++pos_;
    return s;
  }

  size_t floor() const { return marks_.empty() ? 0 : marks_.back(); }
  const Value& top() {
    if (stack_.size() <= floor()) error("stack underflow");
    return stack_.back();
  }
  Value pop() {
    top();
    Value v = std::move(stack_.back());
    stack_.pop_back();
    return v;
  }
  std::vector<Value> pop_mark() {
    if (marks_.empty()) error("no MARK to pop to");
    std::vector<Value> items(std::make_move_iterator(stack_.begin() + marks_.back()),
                             std::make_move_iterator(stack_.end()));
    stack_.resize(marks_.back());
    marks_.pop_back();
    return items;
  }
  std::string pop_string() {
    Value v = pop();
    auto s = std::get_if<std::string>(&v);
    if (!s) error("expected a str, got " + describe(v));
    return *s;
  }
  List& top_list() {
    auto l = std::get_if<std::shared_ptr<List>>(&top());
    if (!l) error("APPEND to " + describe(top()));
    return **l;
  }
  Dict& top_dict() {
    auto d = std::get_if<std::shared_ptr<Dict>>(&top());
    if (!d) error("SETITEM on " + describe(top()));
    return **d;
  }

  void memo_put(uint32_t index) { memo_[index] = top(); }
  void memo_get(uint32_t index) {
    auto it = memo_.find(index);
    if (it == memo_.end()) error("memo entry " + std::to_string(index) + " read before it was written");
    stack_.push_back(it->second);
  }

  int64_t as_int(const Value& v, const char* what) const {
    auto i = std::get_if<int64_t>(&v);
    if (!i) error(std::string(what) + " is " + describe(v) + ", expected an int");
    return *i;
  }
  bool as_bool(const Value& v, const char* what) const {
    auto b = std::get_if<bool>(&v);
    if (!b) error(std::string(what) + " is " + describe(v) + ", expected a bool");
    return *b;
  }
  std::vector<int64_t> as_ints(const Value& v, const char* what) const {
    auto t = std::get_if<std::shared_ptr<Tuple>>(&v);
    if (!t) error(std::string(what) + " is " + describe(v) + ", expected a tuple");
    std::vector<int64_t> out;
    for (const Value& item : (*t)->items) {
      out.push_back(as_int(item, what));
      if (out.back() < 0) error(std::string(what) + " has a negative value");
    }
    return out;
  }

  // BINPERSID: torch.save's storage reference ('storage', <torch.XStorage>, key, location, numel).
  Value persistent_load(const Value& pid) {
    auto t = std::get_if<std::shared_ptr<Tuple>>(&pid);
    const auto* items = t ? &(*t)->items : nullptr;
    if (!items || items->size() != 5 || !std::holds_alternative<std::string>((*items)[0]) ||
        std::get<std::string>((*items)[0]) != "storage")
      error("persistent id is not a ('storage', type, key, location, numel) tuple");
    auto type = std::get_if<std::shared_ptr<Global>>(&(*items)[1]);
    auto key = std::get_if<std::string>(&(*items)[2]);
    if (!type || !key) error("malformed storage reference");
    torch::ScalarType dtype;
    if ((*type)->module != "torch" || !storage_dtype((*type)->name, dtype))
      error("unsupported storage type " + (*type)->qualified());
    const int64_t numel = as_int((*items)[4], "storage size");
    if (numel < 0) error("negative storage size");
    auto& slot = storages_[*key];
    if (!slot) {
      slot = std::make_shared<StorageRef>(StorageRef{*key, dtype, numel});
    } else if (slot->dtype != dtype || slot->numel != numel) {
      error("storage " + *key + " is referenced with two different types or sizes");
    }
    return slot;
  }

  Value reduce(const Value& callable, const Value& args_value) {
    auto g = std::get_if<std::shared_ptr<Global>>(&callable);
    if (!g) error("REDUCE calls " + describe(callable));
    auto t = std::get_if<std::shared_ptr<Tuple>>(&args_value);
    if (!t) error("REDUCE arguments are " + describe(args_value));
    const std::string name = (*g)->qualified();
    const std::vector<Value>& args = (*t)->items;
    if (name == "collections.OrderedDict") {
      if (!args.empty()) error("OrderedDict built with arguments");
      return std::make_shared<Dict>();
    }
    if (name == "torch._utils._rebuild_tensor_v2") {
      // (storage, storage_offset, size, stride, requires_grad, backward_hooks[, metadata])
      if (args.size() != 6 && args.size() != 7)
        error("_rebuild_tensor_v2 with " + std::to_string(args.size()) + " arguments");
      auto storage = std::get_if<std::shared_ptr<StorageRef>>(&args[0]);
      if (!storage) error("_rebuild_tensor_v2 of " + describe(args[0]));
      auto tensor = std::make_shared<TensorRef>(
          TensorRef{*storage, as_int(args[1], "storage offset"), as_ints(args[2], "tensor size"),
                    as_ints(args[3], "tensor stride"), as_bool(args[4], "requires_grad")});
      check_view(*tensor);
      return tensor;
    }
    // LibTorch's torch::pickle_save tags a typed dict with its TorchScript type: the dict itself.
    if (name == "torch.jit._pickle.restore_type_tag") {
      if (args.size() != 2) error("restore_type_tag with " + std::to_string(args.size()) + " arguments");
      return args[0];
    }
    if (name == "torch._utils._rebuild_parameter") {  // (data, requires_grad, backward_hooks)
      if (args.size() != 3) error("_rebuild_parameter with " + std::to_string(args.size()) + " arguments");
      auto data = std::get_if<std::shared_ptr<TensorRef>>(&args[0]);
      if (!data) error("_rebuild_parameter of " + describe(args[0]));
      auto tensor = std::make_shared<TensorRef>(**data);
      tensor->requires_grad = as_bool(args[1], "requires_grad");
      return tensor;
    }
    return std::make_shared<Object>(Object{name});
  }

  // The view must lie inside its storage: the tensor is later set onto the record's bytes.
  void check_view(const TensorRef& t) const {
    if (t.sizes.size() != t.strides.size()) error("tensor size and stride differ in length");
    if (t.offset < 0) error("negative storage offset");
    bool empty = false;
    int64_t last = t.offset;  // storage index of the view's last element
    for (size_t d = 0; d < t.sizes.size(); ++d) {
      int64_t step;
      if (t.sizes[d] == 0)
        empty = true;
      else if (__builtin_mul_overflow(t.sizes[d] - 1, t.strides[d], &step) || __builtin_add_overflow(last, step, &last))
        error("tensor view overflows");
    }
    if (empty ? t.offset > t.storage->numel : last >= t.storage->numel)
      error("tensor view reaches past the end of storage " + t.storage->key);
  }

  // BUILD on a dict sets attributes: the only one kept is OrderedDict's `_metadata`.
  void build(const Value& state) {
    const Value& target = top();
    if (std::holds_alternative<std::shared_ptr<Object>>(target)) return;
    auto d = std::get_if<std::shared_ptr<Dict>>(&target);
    auto attrs = std::get_if<std::shared_ptr<Dict>>(&state);
    if (!d || !attrs) error("BUILD of " + describe(target) + " from " + describe(state));
    if (const Value* metadata = dict_get(**attrs, "_metadata")) {
      auto m = std::get_if<std::shared_ptr<Dict>>(metadata);
      if (!m) error("_metadata is " + describe(*metadata));
      (*d)->metadata = *m;
    }
  }

  const std::string& path_;
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0, op_pos_ = 0;
  std::vector<Value> stack_;
  std::vector<size_t> marks_;  // stack heights at each MARK
  std::unordered_map<uint32_t, Value> memo_;
  std::map<std::string, std::shared_ptr<StorageRef>> storages_;
};

// Explains why a file that does not start with "PK" is not readable, and what to do about it.
[[noreturn]] void fail_not_zip(const std::string& path, const std::string& head) {
  const std::string convert =
      "load it in Python and save it again with torch.save(sd, f, _use_new_zipfile_serialization=True)";
  if (head.empty()) fail(path, "empty file, not a torch.save zip archive");
  const auto b = [&](size_t i) { return i < head.size() ? static_cast<uint8_t>(head[i]) : 0; };
  if (b(0) == 0x80 && b(1) == 0x02 && b(2) == 0x8a)  // pickled magic number 0x1950a86a20f9469cfc6c
    fail(path, "legacy (pre-1.6) torch.save format, not a zip archive: " + convert);
  if (b(0) == 0x80) fail(path, "a plain pickle, not a torch.save zip archive: " + convert);
  bool text = true;
  for (char c : head) text = text && (static_cast<uint8_t>(c) >= 0x20 || c == '\n' || c == '\r' || c == '\t');
  if (text && head.rfind("version https://git-lfs", 0) == 0)
    fail(path, "a Git LFS pointer (a text file), not the checkpoint itself: fetch it with git lfs pull");
  if (text) fail(path, "a text file, not a torch.save zip archive");
  std::string bytes;
  for (size_t i = 0; i < 4 && i < head.size(); ++i) bytes += " " + hex_byte(b(i));
  fail(path, "not a zip archive (starts with" + bytes + "); a torch.save checkpoint starts with \"PK\": " + convert);
}

bool is_state_dict(const Dict& d);

// The state dict the caller asked for, or an error that says what the file holds instead. With `wrappers`
// empty it is the pickled object itself; else the top-level dict itself when it is a state dict and
// `top_if_state_dict`, or else the value under the first of `wrappers` that the dict has.
const Dict& select_state_dict(const std::string& path, const Value& root, const std::vector<std::string>& wrappers,
                              bool top_if_state_dict, bool torchscript) {
  if (auto obj = std::get_if<std::shared_ptr<Object>>(&root)) {
    std::string problem = "holds a pickled " + (*obj)->class_name + " object, not a state_dict";
    if (torchscript)
      problem += ": it is a TorchScript archive (torch.jit.save), load it with torch::jit::load";
    else
      problem += ": save the model's weights with torch.save(model.state_dict(), f)";
    fail(path, problem);
  }
  auto top = std::get_if<std::shared_ptr<Dict>>(&root);
  if (!top) fail(path, "holds " + describe(root) + ", not a state_dict (a dict of str -> tensor)");
  if (wrappers.empty() || (top_if_state_dict && is_state_dict(**top))) return **top;
  const Value* inner = nullptr;
  std::string key;
  for (const std::string& k : wrappers)
    if ((inner = dict_get(**top, k))) {
      key = k;
      break;
    }
  if (!inner) {
    if (top_if_state_dict) return **top;  // not a state dict: reading it says why
    std::string keys;
    for (const auto& [k, v] : (*top)->items)
      if (auto s = std::get_if<std::string>(&k)) keys += (keys.empty() ? "'" : ", '") + *s + "'";
    fail(path, "has no key '" + wrappers.front() + "' (its str keys: " + (keys.empty() ? "none" : keys) + ")");
  }
  auto d = std::get_if<std::shared_ptr<Dict>>(inner);
  if (!d) fail(path, "'" + key + "' holds " + describe(*inner) + ", not a state_dict");
  return **d;
}

bool is_state_dict(const Dict& d) {
  for (const auto& [k, v] : d.items)
    if (!std::holds_alternative<std::string>(k) || !std::holds_alternative<std::shared_ptr<TensorRef>>(v)) return false;
  return !d.items.empty();
}

// Names the keys of `d` that hold a state dict, for the hint to pass nested_key.
std::string wrapped_state_dicts(const Dict& d) {
  std::string keys;
  for (const auto& [k, v] : d.items) {
    auto s = std::get_if<std::string>(&k);
    auto inner = std::get_if<std::shared_ptr<Dict>>(&v);
    if (s && inner && is_state_dict(**inner)) keys += (keys.empty() ? "'" : " or '") + *s + "'";
  }
  return keys;
}

class StorageCache {
 public:
  StorageCache(const std::string& path, caffe2::serialize::PyTorchStreamReader& reader)
      : path_(path), reader_(reader) {}

  // The storage, read once however many tensors view it.
  const c10::Storage& get(const StorageRef& s, const std::string& entry) {
    auto it = storages_.find(s.key);
    if (it == storages_.end()) {
      const std::string name = "data/" + s.key;
      if (!reader_.hasRecord(name)) fail(path_, "missing data record '" + name + "' (storage of '" + entry + "')");
      auto [data, size] = reader_.getRecord(name);
      const size_t needed = static_cast<size_t>(s.numel) * c10::elementSize(s.dtype);
      if (size < needed)
        fail(path_, "data record '" + name + "' holds " + std::to_string(size) + " bytes, its tensors need " +
                        std::to_string(needed));
      it = storages_.emplace(s.key, c10::Storage(c10::Storage::use_byte_size_t(), size, std::move(data))).first;
    }
    return it->second;
  }

 private:
  const std::string& path_;
  caffe2::serialize::PyTorchStreamReader& reader_;
  std::map<std::string, c10::Storage> storages_;
};

PythonStateDict read_archive(const std::string& path, caffe2::serialize::PyTorchStreamReader& reader,
                             const std::vector<std::string>& wrappers, bool top_if_state_dict) {
  if (reader.hasRecord("byteorder")) {  // written by PyTorch >= 2.1
    auto [data, size] = reader.getRecord("byteorder");
    if (std::string(static_cast<const char*>(data.get()), size) != "little")
      fail(path, "big-endian archive: only little-endian checkpoints are supported");
  }
  if (!reader.hasRecord("data.pkl")) fail(path, "zip archive without data.pkl: not a torch.save checkpoint");
  auto [pickle, pickle_size] = reader.getRecord("data.pkl");
  const Value root = Unpickler(path, static_cast<const uint8_t*>(pickle.get()), pickle_size).run();
  const Dict& dict = select_state_dict(path, root, wrappers, top_if_state_dict, reader.hasRecord("constants.pkl"));

  // Check every entry before reading any storage.
  for (const auto& [key, value] : dict.items) {
    auto name = std::get_if<std::string>(&key);
    if (!name) fail(path, "state_dict key is " + describe(key) + ", expected a str");
    if (!std::holds_alternative<std::shared_ptr<TensorRef>>(value)) {
      std::string problem = "entry '" + *name + "' is " + describe(value) + ", not a tensor: not a state_dict";
      const std::string wrapped = wrappers.empty() ? wrapped_state_dicts(dict) : "";
      if (!wrapped.empty()) problem += "; it wraps one under " + wrapped + ": pass that as nested_key";
      fail(path, problem);
    }
  }

  // A storage that only one entry views, whole and contiguous, becomes that tensor's memory as it is;
  // any other view is copied out, so that no two returned tensors share memory.
  std::map<std::string, int> views;
  for (const auto& item : dict.items) ++views[std::get<std::shared_ptr<TensorRef>>(item.second)->storage->key];

  PythonStateDict out;
  StorageCache storages(path, reader);
  for (const auto& [key, value] : dict.items) {
    const std::string& name = std::get<std::string>(key);
    const TensorRef& t = *std::get<std::shared_ptr<TensorRef>>(value);
    torch::Tensor tensor = torch::empty({0}, torch::TensorOptions().dtype(t.storage->dtype))
                               .set_(storages.get(*t.storage, name), t.offset, t.sizes, t.strides);
    const bool whole = t.offset == 0 && tensor.numel() == t.storage->numel && tensor.is_contiguous();
    if (!whole || views[t.storage->key] > 1) tensor = tensor.clone(at::MemoryFormat::Contiguous);
    if (t.requires_grad && tensor.is_floating_point()) tensor.set_requires_grad(true);
    out.entries.emplace_back(name, std::move(tensor));
  }
  if (dict.metadata) {
    for (const auto& [prefix, entry] : dict.metadata->items) {
      auto p = std::get_if<std::string>(&prefix);
      auto fields = std::get_if<std::shared_ptr<Dict>>(&entry);
      const Value* version = p && fields ? dict_get(**fields, "version") : nullptr;
      if (auto v = version ? std::get_if<int64_t>(version) : nullptr) out.metadata_versions[*p] = *v;
    }
  }
  return out;
}

std::string read_head(std::istream& in, size_t n) {
  std::string head(n, '\0');
  in.read(&head[0], static_cast<std::streamsize>(n));
  head.resize(static_cast<size_t>(in.gcount()));
  return head;
}

}  // namespace

bool is_zip_checkpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return read_head(in, 2) == "PK";
}

namespace {

PythonStateDict read_state_dict(const std::string& path, const std::vector<std::string>& wrappers,
                                bool top_if_state_dict) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail(path, "a directory, not a checkpoint file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open the file");
  if (!is_zip_checkpoint(path)) fail_not_zip(path, read_head(in, 64));
  try {
    // The reader finds the archive's folder prefix ("<name>/") itself: record names here are relative.
    caffe2::serialize::PyTorchStreamReader reader(path);
    return read_archive(path, reader, wrappers, top_if_state_dict);
  } catch (const c10::Error& e) {
    fail(path, std::string("cannot read the zip archive (truncated or corrupt?): ") + e.what_without_backtrace());
  }
}

}  // namespace

PythonStateDict read_python_state_dict(const std::string& path, const std::string& nested_key) {
  return read_state_dict(path, nested_key.empty() ? std::vector<std::string>{} : std::vector{nested_key}, false);
}

PythonStateDict read_state_dict_or_wrapped(const std::string& path, const std::vector<std::string>& wrapper_keys) {
  return read_state_dict(path, wrapper_keys, true);
}

}  // namespace ragrasp
