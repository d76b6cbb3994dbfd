// TempVector: a std::vector whose resize and size constructor leave trivially constructible
// elements uninitialised. For large temporaries that a parallel loop fills completely, so that the
// pages are first touched there, in parallel, instead of by a serial zero fill.
#pragma once
#include <memory>
#include <new>
#include <utility>
#include <vector>

namespace gx::ana {

template <class T>
struct UninitAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitAllocator<U>;
  };
  UninitAllocator() = default;
  template <class U>
  UninitAllocator(const UninitAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
};

template <class T>
using TempVector = std::vector<T, UninitAllocator<T>>;

}  // namespace gx::ana
