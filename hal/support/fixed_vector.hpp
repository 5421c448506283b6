#pragma once
// A vector whose capacity is fixed at start-up. push_back beyond the capacity is refused (returns
// false) instead of reallocating, so reaching a capacity is a defined outcome the caller handles,
// and the tick loop never touches the heap. (EASTL's fixed_vector silently falls back to the heap;
// this one never does.)
#include <cstddef>
#include <vector>

namespace sae {

template <typename T>
class FixedVector {
 public:
  FixedVector() = default;
  explicit FixedVector(std::size_t capacity) { reserve_capacity(capacity); }

  // Start-up only: reserves storage for exactly `capacity` elements, and touches it, so that the
  // tick loop never takes a page fault on first use (a fault costs the tick it lands in: up to
  // 80 ms seen in one SLAM slice) and resident memory is what was reserved.
  void reserve_capacity(std::size_t capacity) {
    data_.clear();
    data_.shrink_to_fit();
    data_.reserve(capacity);
    data_.resize(capacity);
    data_.clear();
    capacity_ = capacity;
  }

  bool push_back(const T& value) {
    if (data_.size() >= capacity_) return false;
    data_.push_back(value);
    return true;
  }
  void pop_back() { data_.pop_back(); }
  void clear() { data_.clear(); }
  // Shrinks or grows within the capacity; returns false (and does nothing) beyond it.
  bool resize(std::size_t size, const T& value = T()) {
    if (size > capacity_) return false;
    data_.resize(size, value);
    return true;
  }
  void erase_at(std::size_t index) {
    data_.erase(data_.begin() + static_cast<std::ptrdiff_t>(index));
  }

  std::size_t size() const { return data_.size(); }
  std::size_t capacity() const { return capacity_; }
  bool empty() const { return data_.empty(); }
  bool full() const { return data_.size() >= capacity_; }
  static constexpr std::size_t bytes_for(std::size_t capacity) { return capacity * sizeof(T); }

  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  T& back() { return data_.back(); }
  const T& back() const { return data_.back(); }
  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  typename std::vector<T>::iterator begin() { return data_.begin(); }
  typename std::vector<T>::iterator end() { return data_.end(); }
  typename std::vector<T>::const_iterator begin() const { return data_.begin(); }
  typename std::vector<T>::const_iterator end() const { return data_.end(); }

 private:
  std::vector<T> data_;
  std::size_t capacity_ = 0;
};

}  // namespace sae
