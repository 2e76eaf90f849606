#include "proxfusion/idlcodec/idl_schema.h"

#include <dirent.h>
#include <limits.h>
#include <stdlib.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

namespace proxfusion::idlcodec {

namespace {

std::string normalize_primitive(const std::string& name) {
  static const std::map<std::string, std::string> synonyms = {{"octet", "uint8"},
                                                              {"short", "int16"},
                                                              {"unsigned short", "uint16"},
                                                              {"long", "int32"},
                                                              {"unsigned long", "uint32"},
                                                              {"long long", "int64"},
                                                              {"unsigned long long", "uint64"},
                                                              {"bool", "boolean"},
                                                              {"char", "char"}};
  const auto it = synonyms.find(name);
  return it == synonyms.end() ? name : it->second;
}

const std::set<std::string>& primitives() {
  static const std::set<std::string> names = {"boolean", "char",   "int8",  "uint8",  "int16", "uint16",
                                              "int32",   "uint32", "int64", "uint64", "float", "double"};
  return names;
}

struct Token {
  enum class Kind { kIdent, kNumber, kString, kPunct, kEnd };
  Kind kind = Kind::kEnd;
  std::string text;
  int line = 0;
};

}  // namespace

std::string TypeRef::canonical() const {
  std::string base;
  switch (kind) {
    case Kind::kPrimitive:
    case Kind::kStruct:
      base = name;
      break;
    case Kind::kString:
      base = bound ? "string<" + std::to_string(bound) + ">" : "string";
      break;
    case Kind::kSequence:
      base = "sequence<" + element.front().canonical() + (bound ? "," + std::to_string(bound) : "") + ">";
      break;
  }
  for (uint32_t dim : array_dims) base += "[" + std::to_string(dim) + "]";
  return base;
}

bool StructDef::keyed() const {
  return std::any_of(fields.begin(), fields.end(), [](const Field& f) { return f.key; });
}

std::string ros2_dds_name(const std::string& scoped_name) {
  const auto last = scoped_name.rfind("::");
  if (last == std::string::npos) return scoped_name + "_";
  return scoped_name.substr(0, last) + "::dds_::" + scoped_name.substr(last + 2) + "_";
}

class Parser {
 public:
  Parser(Schema& schema, std::string text, std::string name, std::vector<std::string> include_dirs)
      : schema_(schema), text_(std::move(text)), name_(std::move(name)), include_dirs_(std::move(include_dirs)) {}

  void run() {
    tokenize();
    while (peek().kind != Token::Kind::kEnd) definition();
  }

 private:
  [[noreturn]] void fail(const std::string& what, int line) const {
    throw IdlError(name_ + ":" + std::to_string(line) + ": " + what);
  }

  // ---- lexing
  void tokenize() {
    size_t i = 0;
    int line = 1;
    bool line_start = true;
    while (i < text_.size()) {
      const char c = text_[i];
      if (c == '\n') {
        ++line;
        ++i;
        line_start = true;
        continue;
      }
      if (std::isspace(static_cast<unsigned char>(c))) {
        ++i;
        continue;
      }
      if (line_start && c == '#') {
        const size_t end = text_.find('\n', i);
        directive(text_.substr(i, end == std::string::npos ? std::string::npos : end - i), line);
        i = end == std::string::npos ? text_.size() : end;
        continue;
      }
      line_start = false;
      if (c == '/' && i + 1 < text_.size() && text_[i + 1] == '/') {
        while (i < text_.size() && text_[i] != '\n') ++i;
        continue;
      }
      if (c == '/' && i + 1 < text_.size() && text_[i + 1] == '*') {
        const size_t end = text_.find("*/", i + 2);
        if (end == std::string::npos) fail("unterminated comment", line);
        line += static_cast<int>(std::count(text_.begin() + i, text_.begin() + end, '\n'));
        i = end + 2;
        continue;
      }
      Token token;
      token.line = line;
      if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
        size_t j = i;
        while (j < text_.size() && (std::isalnum(static_cast<unsigned char>(text_[j])) || text_[j] == '_')) ++j;
        token.kind = Token::Kind::kIdent;
        token.text = text_.substr(i, j - i);
        i = j;
      } else if (std::isdigit(static_cast<unsigned char>(c)) ||
                 ((c == '-' || c == '.') && i + 1 < text_.size() &&
                  std::isdigit(static_cast<unsigned char>(text_[i + 1])))) {
        size_t j = i + 1;
        while (j < text_.size() &&
               (std::isalnum(static_cast<unsigned char>(text_[j])) || text_[j] == '.' ||
                ((text_[j] == '-' || text_[j] == '+') && (text_[j - 1] == 'e' || text_[j - 1] == 'E')))) {
          ++j;
        }
        token.kind = Token::Kind::kNumber;
        token.text = text_.substr(i, j - i);
        i = j;
      } else if (c == '"') {
        size_t j = i + 1;
        while (j < text_.size() && text_[j] != '"') {
          if (text_[j] == '\\') ++j;
          if (j < text_.size() && text_[j] == '\n') ++line;
          ++j;
        }
        token.kind = Token::Kind::kString;
        token.text = text_.substr(i + 1, j - i - 1);
        i = j + 1;
      } else if (c == ':' && i + 1 < text_.size() && text_[i + 1] == ':') {
        token.kind = Token::Kind::kPunct;
        token.text = "::";
        i += 2;
      } else {
        token.kind = Token::Kind::kPunct;
        token.text = std::string(1, c);
        ++i;
      }
      tokens_.push_back(token);
    }
    Token end;
    end.line = line;
    tokens_.push_back(end);
  }

  void directive(const std::string& text, int line) {
    std::istringstream in(text.substr(1));
    std::string word;
    in >> word;
    if (word != "include") return;  // include guards and pragmas carry no types
    const auto open = text.find_first_of("\"<");
    const auto close = text.find_last_of("\">");
    if (open == std::string::npos || close == std::string::npos || close <= open) fail("bad #include", line);
    const std::string file = text.substr(open + 1, close - open - 1);
    for (const std::string& dir : include_dirs_) {
      const std::string candidate = dir + "/" + file;
      if (std::ifstream(candidate)) {
        schema_.parse_file(candidate, include_dirs_);
        return;
      }
    }
    fail("cannot find included file '" + file + "'", line);
  }

  // ---- parsing
  const Token& peek(size_t ahead = 0) const { return tokens_[std::min(pos_ + ahead, tokens_.size() - 1)]; }
  Token next() { return tokens_[std::min(pos_++, tokens_.size() - 1)]; }
  bool accept(const std::string& text) {
    if (peek().kind != Token::Kind::kString && peek().text == text) {
      ++pos_;
      return true;
    }
    return false;
  }
  void expect(const std::string& text) {
    if (!accept(text)) fail("expected '" + text + "', found '" + peek().text + "'", peek().line);
  }
  std::string identifier() {
    const Token token = next();
    if (token.kind != Token::Kind::kIdent) fail("expected a name, found '" + token.text + "'", token.line);
    return token.text;
  }
  uint32_t number() {
    const Token token = next();
    if (token.kind != Token::Kind::kNumber) fail("expected a number, found '" + token.text + "'", token.line);
    return static_cast<uint32_t>(std::stoul(token.text));
  }

  std::string scope_prefix() const {
    std::string prefix;
    for (const std::string& part : scope_) prefix += part + "::";
    return prefix;
  }

  // Annotations: returns true if @key was among them.
  bool annotations() {
    bool key = false;
    while (accept("@")) {
      const std::string name = identifier();
      if (name == "key") key = true;
      if (accept("(")) {
        int depth = 1;
        while (depth > 0) {
          const Token token = next();
          if (token.kind == Token::Kind::kEnd) fail("unterminated annotation", token.line);
          if (token.kind == Token::Kind::kPunct && token.text == "(") ++depth;
          if (token.kind == Token::Kind::kPunct && token.text == ")") --depth;
        }
      }
    }
    return key;
  }

  void definition() {
    annotations();
    const Token& token = peek();
    if (token.text == "module") {
      next();
      scope_.push_back(identifier());
      expect("{");
      while (!accept("}")) {
        if (peek().kind == Token::Kind::kEnd) fail("unterminated module", token.line);
        definition();
      }
      accept(";");
      scope_.pop_back();
    } else if (token.text == "struct") {
      struct_definition();
    } else if (token.text == "typedef") {
      next();
      TypeRef type = type_spec();
      const std::string name = identifier();
      array_dims(&type);
      expect(";");
      schema_.typedefs_[scope_prefix() + name] = type;
    } else if (token.text == "const") {
      next();
      ConstantDef def;
      def.type = type_spec().canonical();
      def.scoped_name = scope_prefix() + identifier();
      expect("=");
      while (peek().text != ";" && peek().kind != Token::Kind::kEnd) def.value += next().text;
      expect(";");
      schema_.constants_.push_back(def);
    } else if (token.text == "union" || token.text == "interface" || token.text == "enum" || token.text == "bitset") {
      fail("'" + token.text + "' is not supported by proxfusion's IDL reader", token.line);
    } else if (token.text == ";") {
      next();
    } else {
      fail("unexpected '" + token.text + "'", token.line);
    }
  }

  void struct_definition() {
    const int line = next().line;  // "struct"
    StructDef def;
    def.scoped_name = scope_prefix() + identifier();
    def.file = name_;
    def.line = line;
    if (accept(":")) fail("struct inheritance is not supported", line);
    if (accept(";")) return;  // forward declaration
    expect("{");
    while (!accept("}")) {
      if (peek().kind == Token::Kind::kEnd) fail("unterminated struct", line);
      const bool key = annotations();
      TypeRef type = type_spec();
      for (;;) {
        Field field;
        field.key = key;
        field.name = identifier();
        field.type = type;
        array_dims(&field.type);
        def.fields.push_back(field);
        if (!accept(",")) break;
      }
      expect(";");
    }
    expect(";");
    schema_.add_struct(std::move(def));
  }

  void array_dims(TypeRef* type) {
    std::vector<uint32_t> dims;
    while (accept("[")) {
      dims.push_back(number());
      expect("]");
    }
    // A typedef'd array used with further dimensions: the new ones are outermost.
    dims.insert(dims.end(), type->array_dims.begin(), type->array_dims.end());
    type->array_dims = dims;
  }

  TypeRef type_spec() {
    TypeRef type;
    const Token token = next();
    if (token.text == "sequence") {
      type.kind = TypeRef::Kind::kSequence;
      expect("<");
      type.element.push_back(type_spec());
      if (accept(",")) type.bound = number();
      expect(">");
      return type;
    }
    if (token.text == "string") {
      type.kind = TypeRef::Kind::kString;
      if (accept("<")) {
        type.bound = number();
        expect(">");
      }
      return type;
    }
    if (token.text == "wstring") fail("wstring is not supported", token.line);
    std::string name = token.text;
    if (name == "unsigned") {
      name += " " + identifier();
      if (name == "unsigned long" && peek().text == "long") name += " " + identifier();
    } else if (name == "long" && peek().text == "long") {
      name += " " + identifier();
    } else if (name == "long" && peek().text == "double") {
      fail("long double is not supported", token.line);
    }
    name = normalize_primitive(name);
    if (primitives().count(name)) {
      type.kind = TypeRef::Kind::kPrimitive;
      type.name = name;
      return type;
    }
    // A scoped name: a typedef or a struct.
    std::string scoped = (name == "::") ? "" : name;
    while (accept("::")) scoped += (scoped.empty() ? "" : "::") + identifier();
    return resolve(scoped, token.line);
  }

  TypeRef resolve(const std::string& name, int line) {
    // Innermost scope first, as IDL does.
    for (int depth = static_cast<int>(scope_.size()); depth >= 0; --depth) {
      std::string prefix;
      for (int i = 0; i < depth; ++i) prefix += scope_[i] + "::";
      const std::string candidate = prefix + name;
      const auto td = schema_.typedefs_.find(candidate);
      if (td != schema_.typedefs_.end()) return td->second;
      if (schema_.find(candidate)) {
        TypeRef type;
        type.kind = TypeRef::Kind::kStruct;
        type.name = candidate;
        return type;
      }
    }
    fail("unknown type '" + name + "'", line);
  }

  Schema& schema_;
  std::string text_;
  std::string name_;
  std::vector<std::string> include_dirs_;
  std::vector<Token> tokens_;
  size_t pos_ = 0;
  std::vector<std::string> scope_;
};

void Schema::add_struct(StructDef def) {
  const auto it = struct_index_.find(def.scoped_name);
  if (it != struct_index_.end()) {
    throw IdlError(def.file + ":" + std::to_string(def.line) + ": struct " + def.scoped_name +
                   " is already defined in " + structs_[it->second].file);
  }
  struct_index_[def.scoped_name] = structs_.size();
  structs_.push_back(std::move(def));
}

void Schema::parse_file(const std::string& path, const std::vector<std::string>& include_dirs) {
  // Each file is read once, however often it is included.
  char resolved[PATH_MAX];
  const std::string key = realpath(path.c_str(), resolved) ? std::string(resolved) : path;
  if (std::find(parsed_files_.begin(), parsed_files_.end(), key) != parsed_files_.end()) return;
  parsed_files_.push_back(key);
  std::ifstream in(path);
  if (!in) throw IdlError(path + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  std::vector<std::string> dirs = include_dirs;
  const auto slash = path.find_last_of('/');
  dirs.insert(dirs.begin(), slash == std::string::npos ? std::string(".") : path.substr(0, slash));
  Parser(*this, text.str(), path, dirs).run();
}

void Schema::parse_text(const std::string& text, const std::string& name,
                        const std::vector<std::string>& include_dirs) {
  Parser(*this, text, name, include_dirs).run();
}

const StructDef* Schema::find(const std::string& scoped_name) const {
  const auto it = struct_index_.find(scoped_name);
  return it == struct_index_.end() ? nullptr : &structs_[it->second];
}

const StructDef* Schema::find_by_dds_name(const std::string& dds_name) const {
  for (const StructDef& def : structs_) {
    if (ros2_dds_name(def.scoped_name) == dds_name || def.scoped_name == dds_name) return &def;
  }
  return nullptr;
}

Schema load_project_schema() {
  std::string path_list;
  if (const char* env = std::getenv("PROXFUSION_IDL_PATH"); env && *env) {
    path_list = env;
  } else {
#ifdef PROXFUSION_IDL_DIRS
    path_list = PROXFUSION_IDL_DIRS;
#endif
  }
  std::vector<std::string> dirs;
  std::stringstream in(path_list);
  std::string dir;
  while (std::getline(in, dir, path_list.find(';') != std::string::npos ? ';' : ':')) {
    if (!dir.empty()) dirs.push_back(dir);
  }
  Schema schema;
  for (const std::string& d : dirs) {
    DIR* handle = opendir(d.c_str());
    if (!handle) throw IdlError("IDL folder " + d + " cannot be read (set PROXFUSION_IDL_PATH)");
    std::vector<std::string> files;
    while (dirent* entry = readdir(handle)) {
      const std::string file = entry->d_name;
      if (file.size() > 4 && file.substr(file.size() - 4) == ".idl") files.push_back(d + "/" + file);
    }
    closedir(handle);
    std::sort(files.begin(), files.end());
    for (const std::string& file : files) schema.parse_file(file, dirs);
  }
  return schema;
}

}  // namespace proxfusion::idlcodec
