#include "assemble/dataset/shard.h"

#include <unistd.h>

#include <atomic>
#include <cstring>
#include <mutex>
#include <system_error>

#include <H5Cpp.h>
#include <fmt/format.h>

#include "assemble/common/error.h"

namespace assemble::dataset::internal {
namespace {

namespace fs = std::filesystem;

constexpr const char* kTemporaryMarker = ".tmp-";

// Debian's libhdf5 is built thread-safe (one global lock), but the C++ wrappers keep reference
// counts of their own; every HDF5 call here runs under this lock. A shard write takes
// milliseconds against seconds of planning per blueprint, so the lock costs nothing measurable.
std::mutex& Hdf5Mutex() {
  static std::mutex mutex;
  return mutex;
}

H5::StrType VariableString() {
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  type.setCset(H5T_CSET_UTF8);
  return type;
}

template <typename T>
struct Types;
template <>
struct Types<float> {
  static const H5::PredType& Memory() { return H5::PredType::NATIVE_FLOAT; }
  static const H5::PredType& File() { return H5::PredType::IEEE_F32LE; }
};
template <>
struct Types<double> {
  static const H5::PredType& Memory() { return H5::PredType::NATIVE_DOUBLE; }
  static const H5::PredType& File() { return H5::PredType::IEEE_F64LE; }
};
template <>
struct Types<std::uint32_t> {
  static const H5::PredType& Memory() { return H5::PredType::NATIVE_UINT32; }
  static const H5::PredType& File() { return H5::PredType::STD_U32LE; }
};
template <>
struct Types<std::uint64_t> {
  static const H5::PredType& Memory() { return H5::PredType::NATIVE_UINT64; }
  static const H5::PredType& File() { return H5::PredType::STD_U64LE; }
};
template <>
struct Types<std::int64_t> {
  static const H5::PredType& Memory() { return H5::PredType::NATIVE_INT64; }
  static const H5::PredType& File() { return H5::PredType::STD_I64LE; }
};

// A dataset of `rows` × `columns` (columns 0: one dimension), contiguous, no filter: the
// DEPENDENCIES measurements (Part 2 §7) found gzip 10× slower to write for 60 % of the size on
// point clouds, and most of a shard is point clouds.
template <typename T>
void Write(H5::Group& group, const std::string& name, const std::vector<T>& values,
           hsize_t columns = 0) {
  const hsize_t rows = columns == 0 ? values.size() : values.size() / columns;
  const hsize_t dims[2] = {rows, columns};
  const H5::DataSpace space(columns == 0 ? 1 : 2, dims);
  H5::DataSet dataset = group.createDataSet(name, Types<T>::File(), space);
  if (!values.empty()) dataset.write(values.data(), Types<T>::Memory());
}

void WriteStrings(H5::Group& group, const std::string& name,
                  const std::vector<std::string>& values) {
  const hsize_t dims[1] = {values.size()};
  const H5::DataSpace space(1, dims);
  const H5::StrType type = VariableString();
  H5::DataSet dataset = group.createDataSet(name, type, space);
  std::vector<const char*> pointers;
  for (const std::string& value : values) pointers.push_back(value.c_str());
  if (!pointers.empty()) dataset.write(pointers.data(), type);
}

void WriteAttribute(H5::H5Object& object, const std::string& name, const std::string& value) {
  const H5::StrType type = VariableString();
  H5::Attribute attribute = object.createAttribute(name, type, H5::DataSpace(H5S_SCALAR));
  attribute.write(type, value);
}

void WriteAttribute(H5::H5Object& object, const std::string& name, std::uint64_t value) {
  H5::Attribute attribute = object.createAttribute(name, H5::PredType::STD_U64LE,
                                                   H5::DataSpace(H5S_SCALAR));
  attribute.write(H5::PredType::NATIVE_UINT64, &value);
}

// Reading: every failure becomes an InputError naming the file.
class ShardReader {
 public:
  explicit ShardReader(const fs::path& path) : path_(path) {}

  [[noreturn]] void Fail(const std::string& what) const {
    throw InputError(fmt::format("{}: {}", path_.string(), what));
  }

  template <typename T>
  std::vector<T> Read(const H5::Group& group, const std::string& name, hsize_t columns = 0) const {
    if (!group.nameExists(name)) Fail(fmt::format("not a dataset shard: '{}' is missing", name));
    H5::DataSet dataset = group.openDataSet(name);
    const H5::DataSpace space = dataset.getSpace();
    const int rank = space.getSimpleExtentNdims();
    hsize_t dims[2] = {0, 0};
    if (rank != (columns == 0 ? 1 : 2)) Fail(fmt::format("'{}' has rank {}", name, rank));
    space.getSimpleExtentDims(dims);
    if (columns != 0 && dims[1] != columns) {
      Fail(fmt::format("'{}' has {} columns, expected {}", name, dims[1], columns));
    }
    std::vector<T> values(dims[0] * (columns == 0 ? 1 : columns));
    if (!values.empty()) dataset.read(values.data(), Types<T>::Memory());
    return values;
  }

  std::vector<std::string> ReadStrings(const H5::Group& group, const std::string& name) const {
    if (!group.nameExists(name)) Fail(fmt::format("not a dataset shard: '{}' is missing", name));
    H5::DataSet dataset = group.openDataSet(name);
    const H5::DataSpace space = dataset.getSpace();
    if (space.getSimpleExtentNdims() != 1) Fail(fmt::format("'{}' is not a list", name));
    hsize_t dims[1] = {0};
    space.getSimpleExtentDims(dims);
    const H5::StrType type = VariableString();
    std::vector<char*> pointers(dims[0], nullptr);
    if (!pointers.empty()) dataset.read(pointers.data(), type);
    std::vector<std::string> values;
    for (char* p : pointers) values.emplace_back(p == nullptr ? "" : p);
    if (!pointers.empty()) H5::DataSet::vlenReclaim(pointers.data(), type, space);
    return values;
  }

  std::string ReadStringAttribute(const H5::H5Object& object, const std::string& name) const {
    if (!object.attrExists(name)) Fail(fmt::format("not a dataset shard: attribute '{}' is missing", name));
    H5::Attribute attribute = object.openAttribute(name);
    std::string value;
    attribute.read(VariableString(), value);
    return value;
  }

 private:
  fs::path path_;
};

PointCloud Rows(const std::vector<float>& values, std::int64_t begin, std::int64_t end) {
  PointCloud cloud(end - begin, 6);
  if (end > begin) std::memcpy(cloud.data(), values.data() + 6 * begin, sizeof(float) * 6 * (end - begin));
  return cloud;
}

void CheckOffsets(const ShardReader& reader, const std::vector<std::int64_t>& offsets,
                  std::size_t count, std::size_t rows, const std::string& name) {
  if (offsets.size() != count + 1) {
    reader.Fail(fmt::format("'{}' has {} entries, expected {}", name, offsets.size(), count + 1));
  }
  if (offsets.front() != 0 || offsets.back() != static_cast<std::int64_t>(rows)) {
    reader.Fail(fmt::format("'{}' does not span its {} rows", name, rows));
  }
  for (std::size_t k = 0; k + 1 < offsets.size(); ++k) {
    if (offsets[k] > offsets[k + 1]) reader.Fail(fmt::format("'{}' decreases at {}", name, k));
  }
}

}  // namespace

bool IsShardTemporary(const fs::path& path) {
  return path.filename().string().find(kTemporaryMarker) != std::string::npos;
}

void WriteShard(const fs::path& path, const std::vector<const BlueprintRecord*>& records,
                const std::string& split) {
  // Flatten: per blueprint, then per part, then rows.
  std::vector<std::string> ids, families, units;
  std::vector<std::uint32_t> num_parts;
  std::vector<double> num_sequences;
  std::vector<std::int64_t> part_offset{0}, target_offset{0}, state_offset{0}, cloud_offset{0};
  std::vector<float> target, poses, clouds;
  std::vector<std::uint64_t> assembled, next;
  for (const BlueprintRecord* record : records) {
    ASSEMBLE_THROW_UNLESS(record != nullptr, "null record");
    ASSEMBLE_THROW_UNLESS(record->part_clouds.size() == record->num_parts &&
                              record->poses.size() == record->num_parts &&
                              record->feasible_states.size() == record->next_parts.size(),
                          "blueprint {}: inconsistent record", record->id);
    ids.push_back(record->id);
    families.push_back(record->family);
    units.push_back(record->units);
    num_parts.push_back(record->num_parts);
    num_sequences.push_back(record->num_sequences);
    target.insert(target.end(), record->target.data(),
                  record->target.data() + record->target.size());
    for (std::uint32_t i = 0; i < record->num_parts; ++i) {
      poses.insert(poses.end(), record->poses[i].data(), record->poses[i].data() + 6);
      const PointCloud& cloud = record->part_clouds[i];
      clouds.insert(clouds.end(), cloud.data(), cloud.data() + cloud.size());
      cloud_offset.push_back(cloud_offset.back() + cloud.rows());
    }
    assembled.insert(assembled.end(), record->feasible_states.begin(), record->feasible_states.end());
    next.insert(next.end(), record->next_parts.begin(), record->next_parts.end());
    part_offset.push_back(part_offset.back() + record->num_parts);
    target_offset.push_back(target_offset.back() + record->target.rows());
    state_offset.push_back(state_offset.back() + static_cast<std::int64_t>(record->feasible_states.size()));
  }

  std::error_code ec;
  if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  if (ec) {
    throw InputError(fmt::format("{}: cannot create the folder: {}", path.parent_path().string(),
                                 ec.message()));
  }
  static std::atomic<std::uint64_t> counter{0};
  const fs::path temporary = path.string() + fmt::format("{}{}-{}", kTemporaryMarker,
                                                         static_cast<long>(getpid()), counter++);
  try {
    std::lock_guard<std::mutex> lock(Hdf5Mutex());
    H5::Exception::dontPrint();
    H5::H5File file(temporary.string(), H5F_ACC_TRUNC);
    H5::Group root = file.openGroup("/");
    WriteAttribute(root, "format", std::string(kShardFormat));
    WriteAttribute(root, "split", split);
    WriteAttribute(root, "num_blueprints", static_cast<std::uint64_t>(records.size()));
    H5::Group blueprint = file.createGroup("blueprint");
    WriteStrings(blueprint, "id", ids);
    WriteStrings(blueprint, "family", families);
    WriteStrings(blueprint, "units", units);
    Write(blueprint, "num_parts", num_parts);
    Write(blueprint, "num_sequences", num_sequences);
    Write(blueprint, "part_offset", part_offset);
    Write(blueprint, "target_offset", target_offset);
    Write(blueprint, "state_offset", state_offset);
    Write(root, "target", target, 6);
    H5::Group part = file.createGroup("part");
    Write(part, "pose", poses, 6);
    Write(part, "cloud_offset", cloud_offset);
    Write(part, "cloud", clouds, 6);
    H5::Group state = file.createGroup("state");
    Write(state, "assembled", assembled);
    Write(state, "next", next);
    file.close();
  } catch (const H5::Exception& e) {
    fs::remove(temporary, ec);
    throw InputError(fmt::format("{}: cannot write the shard: {}", path.string(), e.getDetailMsg()));
  }
  fs::rename(temporary, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw InputError(fmt::format("{}: cannot replace the file: {}", path.string(), ec.message()));
  }
}

std::vector<BlueprintRecord> ReadShard(const fs::path& path) {
  const ShardReader reader(path);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) reader.Fail("no such shard file");
  std::vector<BlueprintRecord> records;
  try {
    std::lock_guard<std::mutex> lock(Hdf5Mutex());
    H5::Exception::dontPrint();
    if (!H5::H5File::isHdf5(path.string())) reader.Fail("not an HDF5 file");
    H5::H5File file(path.string(), H5F_ACC_RDONLY);
    H5::Group root = file.openGroup("/");
    if (reader.ReadStringAttribute(root, "format") != kShardFormat) {
      reader.Fail(fmt::format("not a dataset shard (format is not {})", kShardFormat));
    }
    if (!root.nameExists("blueprint") || !root.nameExists("part") || !root.nameExists("state")) {
      reader.Fail("not a dataset shard: groups blueprint, part, state expected");
    }
    H5::Group blueprint = file.openGroup("blueprint");
    H5::Group part = file.openGroup("part");
    H5::Group state = file.openGroup("state");
    const std::vector<std::string> ids = reader.ReadStrings(blueprint, "id");
    const std::vector<std::string> families = reader.ReadStrings(blueprint, "family");
    const std::vector<std::string> units = reader.ReadStrings(blueprint, "units");
    const auto num_parts = reader.Read<std::uint32_t>(blueprint, "num_parts");
    const auto num_sequences = reader.Read<double>(blueprint, "num_sequences");
    const auto part_offset = reader.Read<std::int64_t>(blueprint, "part_offset");
    const auto target_offset = reader.Read<std::int64_t>(blueprint, "target_offset");
    const auto state_offset = reader.Read<std::int64_t>(blueprint, "state_offset");
    const auto target = reader.Read<float>(root, "target", 6);
    const auto poses = reader.Read<float>(part, "pose", 6);
    const auto cloud_offset = reader.Read<std::int64_t>(part, "cloud_offset");
    const auto clouds = reader.Read<float>(part, "cloud", 6);
    const auto assembled = reader.Read<std::uint64_t>(state, "assembled");
    const auto next = reader.Read<std::uint64_t>(state, "next");
    const std::size_t n = ids.size();
    if (families.size() != n || units.size() != n || num_parts.size() != n ||
        num_sequences.size() != n) {
      reader.Fail("the blueprint lists differ in length");
    }
    const std::size_t total_parts = poses.size() / 6;
    CheckOffsets(reader, part_offset, n, total_parts, "blueprint/part_offset");
    CheckOffsets(reader, target_offset, n, target.size() / 6, "blueprint/target_offset");
    CheckOffsets(reader, state_offset, n, assembled.size(), "blueprint/state_offset");
    CheckOffsets(reader, cloud_offset, total_parts, clouds.size() / 6, "part/cloud_offset");
    if (next.size() != assembled.size()) reader.Fail("state/next and state/assembled differ in length");
    for (std::size_t b = 0; b < n; ++b) {
      BlueprintRecord record;
      record.id = ids[b];
      record.family = families[b];
      record.units = units[b];
      record.num_parts = num_parts[b];
      record.num_sequences = num_sequences[b];
      if (part_offset[b + 1] - part_offset[b] != num_parts[b]) {
        reader.Fail(fmt::format("blueprint {}: num_parts and part_offset disagree", ids[b]));
      }
      record.target = Rows(target, target_offset[b], target_offset[b + 1]);
      for (std::int64_t p = part_offset[b]; p < part_offset[b + 1]; ++p) {
        PoseVector pose;
        std::memcpy(pose.data(), poses.data() + 6 * p, sizeof(float) * 6);
        record.poses.push_back(pose);
        record.part_clouds.push_back(Rows(clouds, cloud_offset[p], cloud_offset[p + 1]));
      }
      record.feasible_states.assign(assembled.begin() + state_offset[b],
                                    assembled.begin() + state_offset[b + 1]);
      record.next_parts.assign(next.begin() + state_offset[b], next.begin() + state_offset[b + 1]);
      records.push_back(std::move(record));
    }
  } catch (const H5::Exception& e) {
    reader.Fail(fmt::format("cannot read the shard: {}", e.getDetailMsg()));
  }
  return records;
}

}  // namespace assemble::dataset::internal
