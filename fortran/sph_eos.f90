!> Tait equation of state (Batchelor 1967; Monaghan 1994) as in SPHysics:
!>   p = B ((rho/rho0)^gamma - 1),  B = c0^2 rho0 / gamma,  c0 = coef sqrt(g h_swl),
!> and the local sound speed c = c0 (rho/rho0)^((gamma-1)/2).
module sph_eos
  use sph_kinds, only: dp
  implicit none
  private
  public :: tait_pressure, tait_density, tait_sound_speed, tait_refresh

contains

  !> (gamma = 7, the usual value, by multiplications: pow is slow and this is called for
  !> every particle twice a step)
  pure elemental real(dp) function tait_pressure(rho, rho0, b, gamma) result(p)
    real(dp), intent(in) :: rho, rho0, b, gamma
    real(dp) :: r, r2
    if (gamma == 7.0_dp) then
      r = rho / rho0
      r2 = r * r
      p = b * (r2 * r2 * r2 * r - 1.0_dp)
    else
      p = b * ((rho / rho0)**gamma - 1.0_dp)
    end if
  end function tait_pressure

  !> Inverse of tait_pressure: the density that gives pressure p.
  pure elemental real(dp) function tait_density(p, rho0, b, gamma) result(rho)
    real(dp), intent(in) :: p, rho0, b, gamma
    rho = rho0 * (1.0_dp + p / b)**(1.0_dp / gamma)
  end function tait_density

  pure elemental real(dp) function tait_sound_speed(rho, rho0, c0, gamma) result(c)
    real(dp), intent(in) :: rho, rho0, c0, gamma
    real(dp) :: r
    if (gamma == 7.0_dp) then
      r = max(rho, 0.0_dp) / rho0
      c = c0 * (r * r * r)
    else
      c = c0 * (max(rho, 0.0_dp) / rho0)**(0.5_dp * (gamma - 1.0_dp))
    end if
  end function tait_sound_speed

  !> p and c of n particles from their densities: tait_pressure and tait_sound_speed over
  !> arrays, with the test on gamma taken once, outside the loop, so that the loop
  !> vectorises (called twice a step; the same operations, so the same values).  The
  !> gamma = 7 formulas are written out again: in the shared library gcc does not inline
  !> the exported functions into the loop, and one call per particle cost 2 % of a step.
  subroutine tait_refresh(n, rho, rho0, b, c0, gamma, p, c)
    integer, intent(in) :: n
    real(dp), intent(in) :: rho(n), rho0, b, c0, gamma
    real(dp), intent(inout) :: p(n), c(n)
    real(dp) :: r, r2, rc
    integer :: i
    if (gamma == 7.0_dp) then
      !$omp parallel do simd private(r, r2, rc) schedule(static)
      do i = 1, n
        r = rho(i) / rho0
        r2 = r * r
        p(i) = b * (r2 * r2 * r2 * r - 1.0_dp)
        rc = max(rho(i), 0.0_dp) / rho0
        c(i) = c0 * (rc * rc * rc)
      end do
      !$omp end parallel do simd
    else
      !$omp parallel do schedule(static)
      do i = 1, n
        p(i) = tait_pressure(rho(i), rho0, b, gamma)
        c(i) = tait_sound_speed(rho(i), rho0, c0, gamma)
      end do
      !$omp end parallel do
    end if
  end subroutine tait_refresh

end module sph_eos
