#pragma once
// The keys of every input file kind (scenario, study, tune, batch, margin): the one list the
// readers take their allowed keys from, and the text of `dfmrac schema` and docs/schema.md.
// A key the list does not name is refused by the reader; a key the list names is read.
#include <string>
#include <vector>

namespace dfmrac {

struct SchemaKey {
  std::string key;
  std::string type;           ///< the type and the allowed values
  std::string default_value;  ///< "required", or the value used when the key is absent
  std::string meaning;
};

struct SchemaTable {
  std::string file;   ///< "scenario", "study", "tune", "batch" or "margin"
  std::string table;  ///< the dotted table name; "" for the top level; "signal: sine" for one kind
  std::string about;  ///< one paragraph
  std::vector<SchemaKey> keys;
};

/// Every table of every file kind, in the order of docs/schema.md.
const std::vector<SchemaTable>& schema();

/// The file kinds, in order: scenario, study, tune, batch, margin.
const std::vector<std::string>& schema_files();

/// The key names of one table. Throws std::logic_error for a table the schema lacks (a reader
/// asking for a table that is not documented is a bug of the toolkit, not of the input).
std::vector<std::string> schema_keys(const std::string& file, const std::string& table);

/// The Markdown reference of one file kind, or of all of them when `file` is empty (the text of
/// docs/schema.md). InputError "schema: unknown file kind 'x' (allowed: ...)" for another name.
std::string schema_markdown(const std::string& file = "");

}  // namespace dfmrac
