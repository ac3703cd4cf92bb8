!> Boundary conditions: the repulsive force of Monaghan & Kos (1999) in the form used by
!> SPHysics v2.2, and the kinematics of moving boundary groups (paddles, gates).
!>
!> Dynamic boundary particles (Dalrymple & Knio 2001) need no routine of their own: they
!> take part in the continuity and momentum sums of sph_forces like fluid particles, but
!> their positions are prescribed.  Extrapolated walls are the same layers of particles,
!> whose density is also relaxed towards the one that the fluid next to them implies
!> (sph_forces).
module sph_boundaries
  use sph_kinds, only: dp, pi
  use sph_state, only: ps, cfg, MOVING_BOUNDARY
  implicit none
  private
  public :: repulsive_setup, repulsive_acceleration, wall_viscosity_acceleration, move_groups

  ! the repulsive force's constants from cfg (repulsive_setup, before each rate evaluation):
  ! 1/(2h), 1/h, g h_swl/c0^2, 1/beta, 1/h_swl, 40/c0, 1/(2 g h_swl)
  real(dp) :: inv_2h = 0.0_dp, inv_h = 0.0_dp, a0_coef = 0.0_dp, inv_beta = 0.0_dp
  real(dp) :: inv_hswl = 0.0_dp, eps_u_coef = 0.0_dp, dyn_coef = 0.0_dp

contains

  !> The constants of repulsive_acceleration, from cfg (the pair loop calls it for every
  !> wall pair; divisions and a square root fewer per pair).
  subroutine repulsive_setup()
    inv_2h = 1.0_dp / (2.0_dp * cfg%h)
    inv_h = 1.0_dp / cfg%h
    a0_coef = cfg%g * cfg%h_swl / cfg%c0**2
    inv_beta = 10.0_dp * sqrt(cfg%g * cfg%h_swl) / cfg%c0
    inv_hswl = 1.0_dp / cfg%h_swl
    eps_u_coef = 40.0_dp / cfg%c0
    dyn_coef = 1.0_dp / (2.0_dp * cfg%g * cfg%h_swl)
  end subroutine repulsive_setup

  !> Acceleration of fluid particle i caused by boundary particle b (Monaghan & Kos 1999;
  !> SPHysics guide eqs. 2.15-2.18):  f = n R(psi) P(xi) (eps_z + eps_u),
  !>   R = A (1 - q)/sqrt(q),  q = psi/(2h),  A = (g h_swl (c_i/c0)^2 - c_i u_n / beta)/h,
  !>   P = (1 + cos(pi |xi| / Delta_b))/2,  which sums to one along a straight wall.
  !> psi and xi are the normal and tangential distances of i from b, u_n the normal
  !> relative velocity (< 0 when approaching), beta = c0 / (10 sqrt(g h_swl)).  Needs
  !> repulsive_setup after any change of cfg.
  pure subroutine repulsive_acceleration(rx, rz, ui, wi, ci, zi, ub, wb, nxb, nzb, zb, spacing, &
                                         fx, fz)
    real(dp), intent(in) :: rx, rz          ! x_i - x_b
    real(dp), intent(in) :: ui, wi, ci, zi  ! fluid particle velocity, sound speed, elevation
    real(dp), intent(in) :: ub, wb, nxb, nzb, zb, spacing
    real(dp), intent(out) :: fx, fz
    real(dp) :: psi, xi, q, un, a, a0, eps_z, eps_u, dyn, r, p
    fx = 0.0_dp
    fz = 0.0_dp
    psi = rx * nxb + rz * nzb
    if (psi <= 0.0_dp) return
    q = psi * inv_2h
    if (q >= 1.0_dp) return
    xi = abs(rx * nzb - rz * nxb)          ! tangent t = (n_z, -n_x)
    if (xi >= spacing) return
    un = (ui - ub) * nxb + (wi - wb) * nzb
    a0 = a0_coef * ci * ci
    if (un > 0.0_dp) then
      a = (a0 - ci * un * inv_beta) * inv_h
    else
      a = a0 * inv_h
    end if
    ! depth factor: full strength at the bed (z = 0) and fading towards the still water level
    dyn = (ub * ub + wb * wb) * dyn_coef
    eps_z = abs(1.0_dp - zb * inv_hswl)
    if (eps_z > 0.98_dp) then
      eps_z = 1.0_dp
    else if (zi > cfg%h_swl) then
      eps_z = 0.02_dp + dyn
    else
      eps_z = 0.02_dp + eps_z + dyn
    end if
    ! approach-velocity factor
    if (un > 0.0_dp) then
      eps_u = 0.0_dp
    else
      eps_u = min(1.0_dp, eps_u_coef * abs(un))
    end if
    r = a * (eps_z + eps_u) * (1.0_dp - q) / sqrt(q)
    p = cos_quarter(0.5_dp * pi * xi / spacing)**2      ! (1 + cos 2y)/2 = cos^2 y
    fx = nxb * r * p
    fz = nzb * r * p
  end subroutine repulsive_acceleration

  !> cos(y) for 0 <= y <= pi/2, by its Taylor series to y^22 (the truncation is under 1e-19
  !> there): the repulsive force needs it for every wall pair, and inlined it costs a
  !> fraction of the library call.
  pure real(dp) function cos_quarter(y) result(c)
    real(dp), intent(in) :: y
    ! (-1)^n / (2n)!, n = 0 .. 11
    real(dp), parameter :: a(0:11) = [1.0_dp, -1.0_dp / 2.0_dp, 1.0_dp / 24.0_dp, -1.0_dp / 720.0_dp, &
      1.0_dp / 40320.0_dp, -1.0_dp / 3628800.0_dp, 1.0_dp / 479001600.0_dp, -1.0_dp / 87178291200.0_dp, &
      1.0_dp / 20922789888000.0_dp, -1.0_dp / 6402373705728000.0_dp, 1.0_dp / 2432902008176640000.0_dp, &
      -1.0_dp / 1124000727777607680000.0_dp]
    real(dp) :: z
    integer :: n
    z = y * y
    c = a(11)
    do n = 10, 0, -1
      c = c * z + a(n)
    end do
  end function cos_quarter

  !> Wall viscosity of the repulsive BC (SPHysics): V_i nu_w (r.gradW)/(r^2 + eta^2) (v_i - v_b).
  pure subroutine wall_viscosity_acceleration(vol_i, r2f, r2, eta2, dvx, dvz, fx, fz)
    real(dp), intent(in) :: vol_i, r2f, r2, eta2, dvx, dvz
    real(dp), intent(out) :: fx, fz
    real(dp) :: c
    c = vol_i * cfg%wall_viscosity * r2f / (r2 + eta2)
    fx = c * dvx
    fz = c * dvz
  end subroutine wall_viscosity_acceleration

  !> Place the moving boundary particles by the rigid motion of their group:
  !> x = pivot + (X, Z) + R(theta) (x_ref - pivot),  v = (U, W) + omega k x (x - pivot - (X, Z)).
  !> kin(:, g) = [X, Z, theta, U, W, omega] of group g.  tau > 0 is the time since the
  !> particles' last placement: their acceleration (ax, az), which the extrapolated walls
  !> need, is then the backward difference of their velocity over tau (0 when tau = 0).
  subroutine move_groups(ng, kin, tau)
    integer, intent(in) :: ng
    real(dp), intent(in) :: kin(6, ng)
    real(dp), intent(in) :: tau
    integer :: i, g
    real(dp) :: ct, st, px, pz, dx, dz, un, wn
    !$omp parallel do private(g, ct, st, px, pz, dx, dz, un, wn) schedule(static)
    do i = 1, ps%n
      if (ps%kind(i) /= MOVING_BOUNDARY) cycle
      g = ps%group(i)
      if (g < 1 .or. g > ng) cycle
      ct = cos(kin(3, g))
      st = sin(kin(3, g))
      px = cfg%pivot_x(g)
      pz = cfg%pivot_z(g)
      dx = ct * (ps%xref(i) - px) - st * (ps%zref(i) - pz)
      dz = st * (ps%xref(i) - px) + ct * (ps%zref(i) - pz)
      ps%x(i) = px + kin(1, g) + dx
      ps%z(i) = pz + kin(2, g) + dz
      un = kin(4, g) - kin(6, g) * dz
      wn = kin(5, g) + kin(6, g) * dx
      if (tau > 0.0_dp) then
        ps%ax(i) = (un - ps%u(i)) / tau
        ps%az(i) = (wn - ps%w(i)) / tau
      else
        ps%ax(i) = 0.0_dp
        ps%az(i) = 0.0_dp
      end if
      ps%u(i) = un
      ps%w(i) = wn
      ps%nx(i) = ct * ps%nxref(i) - st * ps%nzref(i)
      ps%nz(i) = st * ps%nxref(i) + ct * ps%nzref(i)
    end do
    !$omp end parallel do
  end subroutine move_groups

end module sph_boundaries
