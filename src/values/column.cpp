#include "topocoll/values/column.hpp"

#include <algorithm>
#include <cstring>
#include <new>

#include "core/check.hpp"

namespace topocoll {

namespace {
constexpr std::size_t buffer_alignment = 64;
}

Buffer::Buffer(std::size_t bytes) : size_(bytes) {
  // Never a zero-size allocation: a valid pointer keeps numpy and HDF5 happy.
  std::size_t allocated = std::max<std::size_t>(bytes, 1);
  data_ = static_cast<std::byte*>(::operator new(allocated, std::align_val_t(buffer_alignment)));
  std::memset(data_, 0, allocated);
}

Buffer::~Buffer() {
  ::operator delete(data_, std::align_val_t(buffer_alignment));
}

Column::Column(std::string name, FieldType type, std::size_t rows, bool present)
    : name_(std::move(name)),
      type_(type),
      rows_(rows),
      data_(std::make_shared<Buffer>(rows * type.row_size())) {
  if (!present) mask_ = std::make_shared<Buffer>(rows);
}

const std::shared_ptr<Buffer>& Column::mask_buffer() {
  index_valid_ = false;
  materialise_mask();
  return mask_;
}

void Column::materialise_mask() {
  if (mask_) return;
  mask_ = std::make_shared<Buffer>(rows_);
  std::memset(mask_->data(), 1, rows_);
}

const SymbolIndex& Column::symbol_index() {
  if (!index_ || !index_valid_) {
    if (!index_) index_ = std::make_unique<SymbolIndex>();
    const auto* v = reinterpret_cast<const std::int32_t*>(data_->data());
    const auto* m = mask_ ? reinterpret_cast<const std::uint8_t*>(mask_->data()) : nullptr;
    index_->build({v, type_.kind() == FieldKind::symbol ? rows_ : 0},
                  m ? std::span<const std::uint8_t>(m, rows_) : std::span<const std::uint8_t>());
    index_valid_ = true;
  }
  return *index_;
}

void Column::write_symbol(std::size_t row, std::int32_t id, bool present) {
  const bool keep = index_valid_;
  reinterpret_cast<std::int32_t*>(data_->data())[row] = id;
  set_present(row, present);
  if (keep && index_) {
    index_->move(static_cast<Index>(row), present ? id : -1);
    index_valid_ = true;
  }
}

void Column::set_present(std::size_t row, bool present) {
  index_valid_ = false;
  if (!mask_) {
    if (present) return;
    materialise_mask();
  }
  mask_->data()[row] = std::byte(present ? 1 : 0);
}

void Column::set_all_present() {
  index_valid_ = false;
  mask_.reset();
}

std::size_t Column::count_present() const {
  if (!mask_) return rows_;
  return static_cast<std::size_t>(
      std::count_if(mask_->data(), mask_->data() + rows_, [](std::byte b) { return b != std::byte(0); }));
}

void Column::resize(std::size_t rows) {
  if (rows == rows_) return;
  index_valid_ = false;
  const std::size_t row_size = type_.row_size();
  if (rows < rows_) {
    // A view keeps the rows it was made with; the buffer keeps its capacity.
    rows_ = rows;
    return;
  }
  if (rows > rows_) materialise_mask();
  if (data_->size() >= rows * row_size && mask_->size() >= rows) {
    // Room left (edits add cells one by one): the new rows, absent and zero, in place.
    std::memset(data_->data() + rows_ * row_size, 0, (rows - rows_) * row_size);
    std::memset(mask_->data() + rows_, 0, rows - rows_);
    rows_ = rows;
    return;
  }
  // Geometric growth, so that n cells added one at a time cost O(n) copies.
  const std::size_t capacity = std::max(rows, rows_ + rows_ / 2 + 16);
  auto data = std::make_shared<Buffer>(capacity * row_size);
  std::memcpy(data->data(), data_->data(), rows_ * row_size);
  auto mask = std::make_shared<Buffer>(capacity);
  std::memcpy(mask->data(), mask_->data(), rows_);
  data_ = std::move(data);
  mask_ = std::move(mask);
  rows_ = rows;
}

void Column::gather(std::span<const Index> source) {
  index_valid_ = false;
  const std::size_t row_size = type_.row_size();
  const std::size_t rows = source.size();
  auto data = std::make_shared<Buffer>(rows * row_size);
  bool any_absent = false;
  for (std::size_t i = 0; i < rows; ++i) {
    if (source[i] < 0 || !present(static_cast<std::size_t>(source[i]))) any_absent = true;
  }
  std::shared_ptr<Buffer> mask = any_absent ? std::make_shared<Buffer>(rows) : nullptr;
  for (std::size_t i = 0; i < rows; ++i) {
    const Index s = source[i];
    if (s < 0) continue;
    std::memcpy(data->data() + i * row_size, data_->data() + static_cast<std::size_t>(s) * row_size,
                row_size);
    if (mask) mask->data()[i] = std::byte(present(static_cast<std::size_t>(s)) ? 1 : 0);
  }
  data_ = std::move(data);
  mask_ = std::move(mask);
  rows_ = rows;
}

void Column::unshare() {
  const auto own = [](std::shared_ptr<Buffer>& buffer) {
    if (!buffer || buffer.use_count() == 1) return;
    auto copy = std::make_shared<Buffer>(buffer->size());
    std::memcpy(copy->data(), buffer->data(), buffer->size());
    buffer = std::move(copy);
  };
  own(data_);
  own(mask_);
}

void Column::copy_row(std::size_t from, std::size_t to) {
  index_valid_ = false;
  const std::size_t row_size = type_.row_size();
  std::memmove(data_->data() + to * row_size, data_->data() + from * row_size, row_size);
  set_present(to, present(from));
}

std::unique_ptr<Column> Column::clone() const {
  auto copy = std::make_unique<Column>(name_, type_, rows_, true);
  std::memcpy(copy->data_->data(), data_->data(), rows_ * type_.row_size());
  if (mask_) {
    copy->mask_ = std::make_shared<Buffer>(rows_);
    std::memcpy(copy->mask_->data(), mask_->data(), rows_);
  }
  return copy;
}

namespace detail {
void throw_storage_mismatch(const std::string& column, const FieldType& type, const char* requested) {
  TC_FAIL(TypeError, "field '" << column << "' has type " << type.name()
                               << ", which is not stored as the requested C++ type " << requested);
}
}  // namespace detail

}  // namespace topocoll
