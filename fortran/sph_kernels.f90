!> Smoothing kernels in 2-D, all with support radius 2h.
!>
!> For each kernel we provide the value W(r) and the gradient factor F(r) defined by
!> grad_i W(r_ij) = F(r_ij) (r_i - r_j), i.e. F = (1/r) dW/dr.  The routines work on arrays of
!> neighbour distances so that the select case on the kernel is taken once per particle and
!> the loops inside each branch vectorise; the formulas are written once, in kernel_tables.
module sph_kernels
  use sph_kinds, only: dp, pi
  implicit none
  private
  public :: KERNEL_GAUSSIAN, KERNEL_QUADRATIC, KERNEL_CUBIC, KERNEL_WENDLAND
  public :: kernel_is_valid, kernel_values, kernel_gradient_factors, kernel_tables, kernel_w0, kernel_name

  integer, parameter :: KERNEL_GAUSSIAN = 1   !< exp(-q^2), shifted to vanish at q = 2
  integer, parameter :: KERNEL_QUADRATIC = 2  !< Johnson et al. (1996), used by Didier & Neves
  integer, parameter :: KERNEL_CUBIC = 3      !< Monaghan & Lattanzio (1985) cubic spline
  integer, parameter :: KERNEL_WENDLAND = 5   !< Wendland C2 (1995); SPHysics numbering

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
  pure subroutine kernel_tables(kernel, h, n, r2, f, w)
    integer, intent(in) :: kernel, n
    real(dp), intent(in) :: h, r2(n)
    real(dp), intent(out) :: f(n), w(n)
    real(dp) :: adw, adf, q, t, ih
    integer :: k

    ih = 1.0_dp / h
    select case (kernel)
    case (KERNEL_GAUSSIAN)
      ! W = (exp(-q^2) - exp(-4)) / (pi h^2 (1 - 5 exp(-4))): exactly normalised on q <= 2;
      ! dW/dr = -2 q exp(-q^2) / (pi h^3 (1 - 5 e^-4))
      adw = 1.0_dp / (pi * h * h * (1.0_dp - 5.0_dp * e4))
      adf = -2.0_dp / (pi * h**4 * (1.0_dp - 5.0_dp * e4))
      do k = 1, n
        q = sqrt(r2(k)) * ih
        f(k) = merge(adf * exp(-q * q), 0.0_dp, q < 2.0_dp)
        q = min(q, 2.0_dp)
        w(k) = adw * (exp(-q * q) - e4)
      end do
    case (KERNEL_QUADRATIC)
      ! W = 3/(2 pi h^2) (q^2/4 - q + 1), 0 <= q <= 2 (Johnson, Stryk & Beissel 1996);
      ! dW/dq = 3/(2 pi h^2) (q/2 - 1)  ->  F = 3/(2 pi h^4) (1/2 - 1/q)
      adw = 1.5_dp / (pi * h * h)
      adf = 1.5_dp / (pi * h**4)
      do k = 1, n
        q = max(sqrt(r2(k)) * ih, 1.0e-12_dp)
        f(k) = adf * min(0.5_dp - 1.0_dp / q, 0.0_dp)
        q = min(q, 2.0_dp)
        w(k) = adw * (0.25_dp * q * q - q + 1.0_dp)
      end do
    case (KERNEL_CUBIC)
      ! Monaghan & Lattanzio (1985), alpha_D = 10/(7 pi h^2);
      ! dW/dq = alpha_D (-3 q + 9/4 q^2) for q < 1, -3/4 alpha_D (2 - q)^2 for 1 <= q < 2
      adw = 10.0_dp / (7.0_dp * pi * h * h)
      adf = 10.0_dp / (7.0_dp * pi * h**4)
      do k = 1, n
        q = max(sqrt(r2(k)) * ih, 1.0e-12_dp)
        t = max(2.0_dp - q, 0.0_dp)
        if (q < 1.0_dp) then
          f(k) = adf * (-3.0_dp + 2.25_dp * q)
          w(k) = adw * (1.0_dp - 1.5_dp * q * q + 0.75_dp * q * q * q)
        else
          f(k) = -0.75_dp * adf * t * t / q
          w(k) = adw * 0.25_dp * t * t * t
        end if
      end do
    case (KERNEL_WENDLAND)
      ! Wendland C2: alpha_D (1 - q/2)^4 (2q + 1), alpha_D = 7/(4 pi h^2);
      ! dW/dq = -5 alpha_D q (1 - q/2)^3  ->  F = -5 alpha_D (1 - q/2)^3 / h^2
      adw = 7.0_dp / (4.0_dp * pi * h * h)
      adf = -35.0_dp / (4.0_dp * pi * h**4)
      do k = 1, n
        q = sqrt(r2(k)) * ih
        t = max(1.0_dp - 0.5_dp * q, 0.0_dp)
        f(k) = adf * t * t * t
        w(k) = adw * t * t * t * t * (2.0_dp * q + 1.0_dp)
      end do
    case default
      f = 0.0_dp
      w = 0.0_dp
    end select
  end subroutine kernel_tables

end module sph_kernels
