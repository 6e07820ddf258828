// sphark/uninit_vector.hpp — a std::vector whose resize leaves new elements of trivial types
// uninitialised.
//
// std::vector<T>::resize value-initialises (zeroes) what it adds, on the calling thread. For the
// large work arrays of F (the Verlet lists, their distances: ~10^2 entries per particle) that is
// a serial pass over memory the threads overwrite anyway, and it takes every page's first-touch
// fault on one thread. With this allocator resize default-initialises (nothing, for a trivial T):
// the first writes, in the threaded loops, fault the pages in, in parallel. Read nothing that was
// not written. Blocks of 4 MiB and more are aligned to 2 MiB and offered to the kernel for
// transparent huge pages (madvise; where the system allows it): one fault per 2 MiB instead of
// one per 4 KiB page.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

namespace sphark {

template <class T, class A = std::allocator<T>>
class DefaultInitAllocator : public A {
  using Traits = std::allocator_traits<A>;

 public:
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U, typename Traits::template rebind_alloc<U>>;
  };
  using A::A;
  using value_type = typename Traits::value_type;
  value_type *allocate(std::size_t n) {
    constexpr std::size_t kHuge = std::size_t(2) << 20;
    const std::size_t bytes = n * sizeof(value_type);
    if (bytes < 2 * kHuge || alignof(value_type) > kHuge) return Traits::allocate(static_cast<A &>(*this), n);
    const std::size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
    void *p = std::aligned_alloc(kHuge, rounded);
    if (!p) throw std::bad_alloc();
    (void)madvise(p, rounded, MADV_HUGEPAGE);  // a hint: ignored where THP is off
    return static_cast<value_type *>(p);
  }
  void deallocate(value_type *p, std::size_t n) {
    constexpr std::size_t kHuge = std::size_t(2) << 20;
    if (n * sizeof(value_type) < 2 * kHuge || alignof(value_type) > kHuge) Traits::deallocate(static_cast<A &>(*this), p, n);
    else std::free(p);
  }
  // Default-initialisation: no value for a trivial type.
  template <class U>
  void construct(U *p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void *>(p)) U;
  }
  template <class U, class... Args>
  void construct(U *p, Args &&...args) {
    Traits::construct(static_cast<A &>(*this), p, std::forward<Args>(args)...);
  }
};

template <class T>
using UninitVector = std::vector<T, DefaultInitAllocator<T>>;

}  // namespace sphark
