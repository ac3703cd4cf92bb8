!> Probes computed from the particles: free-surface gauges, forces on boundary groups and
!> point pressures.
!>
!> Overtopping at a crest (x_c, z_c): see overtopping_flux.
!>
!> Free surface at x_g: the kernel-summed fluid volume fraction along the vertical line,
!>   c(z) = sum_j V_j W(|(x_g, z) - x_j|),  V_j = m_j / rho_j,
!> equals 1 inside the water and 0 above it; the surface is the highest z where c = 1/2,
!> found by scanning down from above the highest nearby particle in steps of dp/10 and
!> interpolating linearly between the two samples that bracket 1/2.  Isolated droplets
!> (c < 1/2) are ignored.
module sph_gauges
  use sph_kinds, only: dp
  use sph_state
  use sph_kernels, only: kernel_values
  use sph_neighbours, only: cell_size, ncx, ncz, grid_cell_range
  implicit none
  private
  public :: free_surface_level, group_forces, point_pressure, NO_SURFACE
  public :: overtopping_flux, fluid_volume_beyond

  real(dp), parameter :: NO_SURFACE = -1.0e30_dp  !< returned where no water is found
  integer, parameter :: max_column = 20000

contains

  !> Columns of cells whose particles can lie within 2h of x (clamped to the grid).
  pure subroutine columns_near(x, ix1, ix2)
    real(dp), intent(in) :: x
    integer, intent(out) :: ix1, ix2
    real(dp) :: f
    f = (x - cfg%xmin) / cell_size
    if (.not. (f >= 0.0_dp)) f = 0.0_dp
    ix1 = max(min(int(f) + 1, ncx - 2) - 1, 0)
    ix2 = min(min(int(f) + 1, ncx - 2) + 1, ncx - 1)
  end subroutine columns_near

  !> Surface elevation (absolute z) at each of the ng positions xg.
  subroutine free_surface_level(ng, xg, zs)
    integer, intent(in) :: ng
    real(dp), intent(in) :: xg(ng)
    real(dp), intent(out) :: zs(ng)
    integer :: g
    !$omp parallel do schedule(dynamic)
    do g = 1, ng
      zs(g) = surface_at(xg(g))
    end do
    !$omp end parallel do
  end subroutine free_surface_level

  real(dp) function surface_at(xg) result(zsurf)
    real(dp), intent(in) :: xg
    real(dp) :: xc(max_column), zc(max_column), vc(max_column), rr(max_column), ww(max_column)
    real(dp) :: vk(max_column)
    integer :: row_start(0:ncz)
    integer :: n, nk, ix1, ix2, ix, iz, j1, j2, j, k, m, nsample, r1, r2
    real(dp) :: two_h, ztop, z, zprev, c, cprev, step, dxj
    two_h = 2.0_dp * cfg%h
    call columns_near(xg, ix1, ix2)
    n = 0
    ztop = -huge(1.0_dp)
    ! the column's fluid particles within 2h of xg, row of cells by row (row_start(iz) + 1 is
    ! the first of row iz), so that a sample at z needs only the rows beside its own
    do iz = 0, ncz - 1
     row_start(iz) = n
     do ix = ix1, ix2
      call grid_cell_range(ix, iz, j1, j2)
      do j = j1, j2
        if (ps%kind(j) /= FLUID) cycle
        dxj = ps%x(j) - xg
        if (abs(dxj) >= two_h .or. n == max_column) cycle
        n = n + 1
        xc(n) = dxj; zc(n) = ps%z(j); vc(n) = ps%mass(j) / ps%rho(j)
        ztop = max(ztop, zc(n))
      end do
     end do
    end do
    row_start(ncz) = n
    zsurf = NO_SURFACE
    if (n == 0) return
    step = 0.1_dp * cfg%dp_fluid
    z = ztop + two_h
    cprev = 0.0_dp
    zprev = z
    nsample = int((ztop - cfg%zmin + 2.0_dp * two_h) / step) + 2
    do m = 1, nsample
      ! c(z) from the particles within 2h of (xg, z): those of the column within 2h in z,
      ! which lie in the rows of cells next to z's (cells are wider than 2h; the others have
      ! W = 0: leaving them out keeps the sum and spares most kernel values)
      iz = min(max(int((z - cfg%zmin) / cell_size) + 1, 0), ncz - 1)
      r1 = row_start(max(iz - 1, 0)) + 1
      r2 = row_start(min(iz + 2, ncz))
      nk = 0
      do k = r1, r2
        if (abs(zc(k) - z) >= two_h) cycle
        nk = nk + 1
        rr(nk) = sqrt(xc(k)**2 + (zc(k) - z)**2)
        vk(nk) = vc(k)
      end do
      call kernel_values(cfg%kernel, cfg%h, nk, rr, ww)
      c = 0.0_dp
      do k = 1, nk
        c = c + vk(k) * ww(k)
      end do
      if (c >= 0.5_dp) then
        if (m == 1) then
          zsurf = z
        else
          zsurf = z + (zprev - z) * (c - 0.5_dp) / (c - cprev)
        end if
        return
      end if
      cprev = c
      zprev = z
      z = z - step
    end do
  end function surface_at

  !> Force per unit width (N/m) the fluid exerts on each boundary group 1..ng.
  subroutine group_forces(ng, fx, fz)
    integer, intent(in) :: ng
    real(dp), intent(out) :: fx(ng), fz(ng)
    integer :: i, g
    fx = 0.0_dp
    fz = 0.0_dp
    do i = 1, ps%n
      if (ps%kind(i) /= FIXED_BOUNDARY .and. ps%kind(i) /= MOVING_BOUNDARY) cycle
      g = ps%group(i)
      if (g < 1 .or. g > ng) cycle
      fx(g) = fx(g) + ps%fx(i)
      fz(g) = fz(g) + ps%fz(i)
    end do
  end subroutine group_forces

  !> Pressure at points (xp, zp): Shepard interpolation sum_j p_j V_j W / sum_j V_j W over
  !> fluid particles (NaN-free: 0 where no fluid is within 2h).
  subroutine point_pressure(np, xp, zp, pout)
    integer, intent(in) :: np
    real(dp), intent(in) :: xp(np), zp(np)
    real(dp), intent(out) :: pout(np)
    integer :: k, ix1, ix2, ix, iz, izc, j1, j2, j, n
    real(dp) :: rr(1), ww(1), num, den, f
    do k = 1, np
      call columns_near(xp(k), ix1, ix2)
      f = (zp(k) - cfg%zmin) / cell_size
      if (.not. (f >= 0.0_dp)) f = 0.0_dp
      izc = min(int(f) + 1, ncz - 2)
      num = 0.0_dp
      den = 0.0_dp
      n = 0
      do iz = max(izc - 1, 0), min(izc + 1, ncz - 1)
       do ix = ix1, ix2
        call grid_cell_range(ix, iz, j1, j2)
        do j = j1, j2
          if (ps%kind(j) /= FLUID) cycle
          rr(1) = sqrt((ps%x(j) - xp(k))**2 + (ps%z(j) - zp(k))**2)
          if (rr(1) >= 2.0_dp * cfg%h) cycle
          call kernel_values(cfg%kernel, cfg%h, 1, rr, ww)
          num = num + ps%p(j) * ps%mass(j) / ps%rho(j) * ww(1)
          den = den + ps%mass(j) / ps%rho(j) * ww(1)
          n = n + 1
        end do
       end do
      end do
      if (den > 0.0_dp) then
        pout(k) = num / den
      else
        pout(k) = 0.0_dp
      end if
    end do
  end subroutine point_pressure

  !> Overtopping discharge per unit width (m^2/s) across the vertical line x = xc(g) above
  !> the crest level zc(g), positive in +x:
  !>   q = sum_j V_j u_j w1(x_j - xc)   over fluid particles with z_j > zc,
  !> w1(s) = integral W(sqrt(s^2 + z^2)) dz, the kernel's 1-D marginal (unit integral).
  !> Then d/dt sum_j V_j S(x_j - xc) = q, S the kernel-smoothed step: integrated over time,
  !> q gives the volume carried across the line, as a flux gauge measures it.  The line
  !> should stand on a crest at least 4h wide, so that water within 2h of it cannot fall
  !> below z_c.
  subroutine overtopping_flux(ng, xc, zc, q)
    integer, intent(in) :: ng
    real(dp), intent(in) :: xc(ng), zc(ng)
    real(dp), intent(out) :: q(ng)
    integer :: g, ix1, ix2, ix, iz, j1, j2, j
    real(dp) :: s, two_h
    two_h = 2.0_dp * cfg%h
    do g = 1, ng
      q(g) = 0.0_dp
      call columns_near(xc(g), ix1, ix2)
      do iz = 0, ncz - 1
       do ix = ix1, ix2
        call grid_cell_range(ix, iz, j1, j2)
        do j = j1, j2
          if (ps%kind(j) /= FLUID) cycle
          if (ps%z(j) <= zc(g)) cycle
          s = ps%x(j) - xc(g)
          if (abs(s) >= two_h) cycle
          q(g) = q(g) + ps%mass(j) / ps%rho(j) * ps%u(j) * kernel_marginal(s)
        end do
       end do
      end do
    end do
  end subroutine overtopping_flux

  !> w1(s) = 2 integral_0^{zmax} W(sqrt(s^2 + z^2)) dz, zmax = sqrt(4h^2 - s^2), by
  !> 16-point Gauss-Legendre quadrature (the kernels are smooth inside their support).
  real(dp) function kernel_marginal(s) result(w1)
    real(dp), intent(in) :: s
    integer, parameter :: nq = 8
    ! nodes and weights of 16-point Gauss-Legendre on [-1, 1] (positive half; symmetric)
    real(dp), parameter :: xq(nq) = [0.0950125098376374_dp, 0.2816035507792589_dp, &
        0.4580167776572274_dp, 0.6178762444026438_dp, 0.7554044083550030_dp, &
        0.8656312023878318_dp, 0.9445750230732326_dp, 0.9894009349916499_dp]
    real(dp), parameter :: wq(nq) = [0.1894506104550685_dp, 0.1826034150449236_dp, &
        0.1691565193950025_dp, 0.1495959888165767_dp, 0.1246289712555339_dp, &
        0.0951585116824928_dp, 0.0622535239386479_dp, 0.0271524594117541_dp]
    real(dp) :: zmax, half, rr(2 * nq), ww(2 * nq)
    integer :: k
    w1 = 0.0_dp
    zmax = 4.0_dp * cfg%h**2 - s**2
    if (zmax <= 0.0_dp) return
    zmax = sqrt(zmax)
    half = 0.5_dp * zmax
    do k = 1, nq         ! z in [0, zmax]: z = half (1 +- xq)
      rr(k) = sqrt(s**2 + (half * (1.0_dp + xq(k)))**2)
      rr(nq + k) = sqrt(s**2 + (half * (1.0_dp - xq(k)))**2)
    end do
    call kernel_values(cfg%kernel, cfg%h, 2 * nq, rr, ww)
    do k = 1, nq
      w1 = w1 + wq(k) * (ww(k) + ww(nq + k))
    end do
    w1 = 2.0_dp * half * w1
  end function kernel_marginal

  !> Volume per unit width (m^2) of the fluid beyond x = xc(g) (x_j > xc), the particle
  !> bookkeeping that an overtopping gauge is checked against.
  subroutine fluid_volume_beyond(ng, xc, vol)
    integer, intent(in) :: ng
    real(dp), intent(in) :: xc(ng)
    real(dp), intent(out) :: vol(ng)
    integer :: i, g
    vol = 0.0_dp
    do i = 1, ps%n
      if (ps%kind(i) /= FLUID) cycle
      do g = 1, ng
        if (ps%x(i) > xc(g)) vol(g) = vol(g) + ps%mass(i) / ps%rho(i)
      end do
    end do
  end subroutine fluid_volume_beyond

end module sph_gauges
