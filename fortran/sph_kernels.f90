!> Smoothing kernels in 2-D, all with support radius 2h.
!>
!> For each kernel we provide the value W(r) and the gradient factor F(r) defined by
!> grad_i W(r_ij) = F(r_ij) (r_i - r_j), i.e. F = (1/r) dW/dr.  The routines work on arrays of
!> neighbour distances so that the select case on the kernel is taken once per particle and
!> the loops inside each branch vectorise; the formulas are written once, in kernel_tables.
module sph_kernels
  use sph_kinds, only: dp, sp, pi
  implicit none
  private
  public :: KERNEL_GAUSSIAN, KERNEL_QUADRATIC, KERNEL_CUBIC, KERNEL_WENDLAND
  public :: kernel_is_valid, kernel_values, kernel_gradient_factors, kernel_tables, &
            kernel_w0, kernel_name

  integer, parameter :: KERNEL_GAUSSIAN = 1   !< exp(-q^2), shifted to vanish at q = 2
  integer, parameter :: KERNEL_QUADRATIC = 2  !< Johnson et al. (1996), used by Didier & Neves
  integer, parameter :: KERNEL_CUBIC = 3      !< Monaghan & Lattanzio (1985) cubic spline
  integer, parameter :: KERNEL_WENDLAND = 5   !< Wendland C2 (1995); SPHysics numbering

  !> F and W tables in double or (the pair loop of physics.precision = "mixed") single precision
  interface kernel_tables
    module procedure kernel_tables_dp, kernel_tables_sp
  end interface

  ! exp(-4): value of the untruncated Gaussian at the support radius
  real(dp), parameter :: e4 = 0.018315638888734179_dp

contains

  pure logical function kernel_is_valid(kernel)
    integer, intent(in) :: kernel
    kernel_is_valid = any(kernel == [KERNEL_GAUSSIAN, KERNEL_QUADRATIC, KERNEL_CUBIC, KERNEL_WENDLAND])
  end function kernel_is_valid

  function kernel_name(kernel) result(name)
    integer, intent(in) :: kernel
    character(len=16) :: name
    select case (kernel)
    case (KERNEL_GAUSSIAN); name = 'gaussian'
    case (KERNEL_QUADRATIC); name = 'quadratic'
    case (KERNEL_CUBIC); name = 'cubic'
    case (KERNEL_WENDLAND); name = 'wendland'
    case default; name = 'unknown'
    end select
  end function kernel_name

  !> W(0), the self contribution used by the density filters.
  pure real(dp) function kernel_w0(kernel, h) result(w0)
    integer, intent(in) :: kernel
    real(dp), intent(in) :: h
    real(dp) :: r(1), w(1)
    r = 0.0_dp
    call kernel_values(kernel, h, 1, r, w)
    w0 = w(1)
  end function kernel_w0

  !> W(r) for n distances r (zero beyond 2h).
  pure subroutine kernel_values(kernel, h, n, r, w)
    integer, intent(in) :: kernel, n
    real(dp), intent(in) :: h, r(n)
    real(dp), intent(out) :: w(n)
    real(dp) :: f(n)
    call kernel_tables(kernel, h, n, r * r, f, w)
  end subroutine kernel_values

  !> F(r) = (1/r) dW/dr for n distances r > 0 (zero beyond 2h).
  pure subroutine kernel_gradient_factors(kernel, h, n, r, f)
    integer, intent(in) :: kernel, n
    real(dp), intent(in) :: h, r(n)
    real(dp), intent(out) :: f(n)
    real(dp) :: w(n)
    call kernel_tables(kernel, h, n, r * r, f, w)
  end subroutine kernel_gradient_factors

  !> The gradient factor F(r) = (1/r) dW/dr and the value W(r) for n squared distances r2
  !> (both zero beyond 2h; F for r > 0).  One vectorised loop per kernel, the select case
  !> outside it: the pair loop calls this once per particle.
  pure subroutine kernel_tables_dp(kernel, h, n, r2, f, w)
    integer, parameter :: wp = dp
    include 'sph_kernel_tables.inc'
  end subroutine kernel_tables_dp

  !> kernel_tables in single precision (the pair loop of physics.precision = "mixed").
  pure subroutine kernel_tables_sp(kernel, h, n, r2, f, w)
    integer, parameter :: wp = sp
    include 'sph_kernel_tables.inc'
  end subroutine kernel_tables_sp

end module sph_kernels
