!----------------------------------------------------------------------
! droploon.f90 -- AUTO-07p equations file for a droploon on a capillary
!
! Part of the droploon benchmarks (BSD-3-Clause).  Written from scratch
! for this project; no AUTO demo code is used.
!
! Non-dimensional (R0 = 1, gamma0 = 1).  A drop whose interface carries
! surface tension 1 plus an incompressible neo-Hookean skin (G h0 =
! alpha/3), pinned on a capillary of radius rho.  Reference shape: unit
! sphere minus a cap, undeformed arclength s0 in [0, L0], L0 = pi -
! asin(rho), r0 = sin(s0).  AUTO's time t in [0,1] is s0/L0.
!
! Two formulations, selected by NDIM in the constants file:
!   NDIM = 5, NBC = 5, NINT = 2  area and volume as AUTO integral conditions
!   NDIM = 7, NBC = 9, NINT = 0  area and volume as extra ODE states
! The second is far more accurate at equal NTST (see README.md): AUTO
! integrates integral conditions with Newton-Cotes weights on NCOL+1
! equally spaced nodes per interval, which caps the order.
!
! State
!   U(1) = r        U(2) = z        U(3) = psi (tangent angle, 0 at apex)
!   U(4) = sigma_s  (meridional tension)
!   U(5) = s0       (undeformed arclength; FUNC has no explicit t, so
!                    s0 is carried as a state with ds0/dt = L0, s0(0)=0)
!   U(6) = a(s0) = 2 pi int_0^s0 r ls ds0            (NDIM = 7 only)
!   U(7) = v(s0) = pi int_0^s0 r^2 ls sin(psi) ds0   (NDIM = 7 only)
!
! Parameters (NPAR = 7)
!   PAR(1) = lambda_A = A/A0   prescribed area stretch (continuation)
!   PAR(2) = P = DeltaP_hat    normalised pressure (free, DP = 2 P)
!   PAR(3) = alpha             elastic modulus (fixed)
!   PAR(4) = rho = Rn/R0       capillary ratio (fixed)
!   PAR(5) = V/V0              volume stretch (free, via integral cond. 2)
!   PAR(6) = sigma_s at the apex          (output only, set in PVLS)
!   PAR(7) = min over the grid of sigma_s (output only, set in PVLS)
!
! Constitutive law: sigma_s = 1 + (alpha/3)(ls/lp - 1/(ls lp)^3),
!   sigma_phi = 1 + (alpha/3)(lp/ls - 1/(ls lp)^3), lp = r/r0.
! lambda_s (ls) is NOT a state: it is recovered inside FUNC and ICND by a
! safeguarded Newton iteration on sigma_s(ls, lp) = U(4) (monotone in
! ls), converged to machine precision.  The analytic Jacobian (JAC=1)
! differentiates through that inversion by the implicit function
! theorem.  Both JAC=0 (AUTO's finite differences) and JAC=1 work.
!
! Shape equations (d/ds0):
!   r' = ls cos psi, z' = ls sin psi,
!   psi' = ls (2P - sigma_phi sin(psi)/r) / sigma_s,
!   sigma_s' = ls cos(psi) (sigma_phi - sigma_s) / r,
! multiplied by L0 for d/dt.
!
! Apex (s0 = 0) is a regular singular point.  AUTO's collocation equations
! use Gauss points only, but AUTO evaluates the integral conditions (ICND)
! at the mesh points, t = 0 included, and finite differencing perturbs
! s0 to +-1e-7 there.  Below S_APEX we therefore use the apex limits:
! lp = ls (isotropy), sin(psi)/r -> dpsi/ds = P/sigma_s, and
! (sigma_phi - sigma_s)/r -> 0.
!
! BCs: r(0) = z(0) = psi(0) = s0(0) = 0, r(1) = rho, and for NDIM = 7
! also a(0) = v(0) = 0, a(1) = A0 lambda_A, v(1) = V0 PAR(5).
! Integral conditions (NDIM = 5, NINT = 2):
!   int_0^1 L0 2 pi r ls dt            = A0 lambda_A,  A0 = 2 pi (1 + c)
!   int_0^1 L0 pi r^2 ls sin(psi) dt   = V0 PAR(5),    V0 = pi (2+3c-c^3)/3
! with c = sqrt(1 - rho^2).  Free parameters: NBC+NINT-NDIM+1 = 3 in both
! formulations, i.e. ICP = [1, 2, 5] (lambda_A, P, V/V0); PAR(6), PAR(7)
! may be appended to ICP as monitored (overspecified) parameters.
!
! Starting solution (STPNT, IRS=0): the exact reference state at
! lambda_A = 1: r = sin s0, z = 1 - cos s0, psi = s0, sigma_s = 1, P = 1,
! V/V0 = 1.  STPNT must know alpha and rho before AUTO applies the PAR
! values of the constants file, so it reads them from the file
! 'droploon.par' in the working directory ("alpha rho" on one line; the
! driver run_auto.py writes it).  Without that file: alpha = 1, rho = 0.5.
! Do not set PAR(3)/PAR(4) in the constants file to values different
! from droploon.par: the starting profile would not match.
!----------------------------------------------------------------------

!----------------------------------------------------------------------
! Geometry of the reference sector: L0, A0, V0 and their rho-derivatives
!----------------------------------------------------------------------
SUBROUTINE DRL_GEOM(RHO, L0, DL0, A0, DA0, V0, DV0)
  IMPLICIT NONE
  DOUBLE PRECISION, INTENT(IN) :: RHO
  DOUBLE PRECISION, INTENT(OUT) :: L0, DL0, A0, DA0, V0, DV0
  DOUBLE PRECISION, PARAMETER :: PI = 3.14159265358979323846264338327950288D0
  DOUBLE PRECISION C
  C = SQRT(1.D0 - RHO**2)
  L0 = PI - ASIN(RHO)
  DL0 = -1.D0/C
  A0 = 2.D0*PI*(1.D0 + C)
  DA0 = -2.D0*PI*RHO/C
  V0 = PI*(2.D0 + 3.D0*C - C**3)/3.D0
  DV0 = -PI*RHO**3/C
END SUBROUTINE DRL_GEOM

!----------------------------------------------------------------------
! Local kinematics and right-hand side per unit s0.
!
! In : U(5), P, ALPHA
! Out: LS (meridional stretch), DLS(7) its derivatives with respect to
!      the variables (r, z, psi, sigma_s, s0, P, alpha),
!      G(5) the right-hand side d/ds0, DG(5,7) its derivatives.
! The derivative arrays are filled only if NEEDJ is .TRUE.
!----------------------------------------------------------------------
SUBROUTINE DRL_LOCAL(U, P, ALPHA, NEEDJ, LS, DLS, G, DG)
  IMPLICIT NONE
  DOUBLE PRECISION, INTENT(IN) :: U(5), P, ALPHA
  LOGICAL, INTENT(IN) :: NEEDJ
  DOUBLE PRECISION, INTENT(OUT) :: LS, DLS(7), G(5), DG(5,7)
  ! below S_APEX (in s0) the apex limit equations are used
  DOUBLE PRECISION, PARAMETER :: S_APEX = 1.D-5
  DOUBLE PRECISION R, PSI, SS, S0, R0, C0, LP, A3, CT, SP, SPS, CPS
  DOUBLE PRECISION B, DLSDB, SLS, SLP, SA, PLS, PLP, PA, Q, W, X, DX, F, FP
  DOUBLE PRECISION DLP(7), DSP(7), DQ(7), DW(7)
  INTEGER IT

  R = U(1)
  PSI = U(3)
  SS = U(4)
  S0 = U(5)
  A3 = ALPHA/3.D0
  SPS = SIN(PSI)
  CPS = COS(PSI)
  DLS(:) = 0.D0
  DG(:,:) = 0.D0

  IF (S0 < S_APEX) THEN
     ! ---- apex limit: isotropic stretch, lp = ls ----------------------
     ! sigma_s = 1 + (alpha/3)(1 - ls^-6)  =>  ls = b^(-1/6)
     B = 1.D0 - 3.D0*(SS - 1.D0)/ALPHA
     B = MAX(B, 1.D-12)
     LS = B**(-1.D0/6.D0)
     G(1) = LS*CPS
     G(2) = LS*SPS
     G(3) = LS*P/SS
     G(4) = 0.D0
     G(5) = 1.D0
     IF (.NOT. NEEDJ) RETURN
     DLSDB = -LS/(6.D0*B)
     DLS(4) = DLSDB*(-3.D0/ALPHA)
     DLS(7) = DLSDB*(3.D0*(SS - 1.D0)/ALPHA**2)
     DG(1,:) = CPS*DLS
     DG(1,3) = DG(1,3) - LS*SPS
     DG(2,:) = SPS*DLS
     DG(2,3) = DG(2,3) + LS*CPS
     DG(3,:) = (P/SS)*DLS
     DG(3,4) = DG(3,4) - LS*P/SS**2
     DG(3,6) = DG(3,6) + LS/SS
     RETURN
  END IF

  ! ---- regular points --------------------------------------------------
  R0 = SIN(S0)
  C0 = COS(S0)
  ! guard against non-physical Newton iterates (r <= 0): never a solution
  R = MAX(R, 1.D-12*R0)
  LP = R/R0

  ! Safeguarded Newton for f(x) = x/lp - (x lp)^-3 - 3(sigma_s - 1)/alpha.
  ! f is increasing and concave in x > 0, so from any start Newton is
  ! monotone after at most one step (positivity enforced by halving).
  CT = 3.D0*(SS - 1.D0)/ALPHA
  X = LP*MAX(1.D0 + CT, 0.5D0)
  DO IT = 1, 100
     F = X/LP - 1.D0/(X*LP)**3 - CT
     FP = 1.D0/LP + 3.D0/(X**4*LP**3)
     DX = F/FP
     IF (X - DX <= 0.D0) THEN
        X = 0.5D0*X
     ELSE
        X = X - DX
        IF (ABS(DX) <= 1.D-13*X) EXIT
     END IF
  END DO
  LS = X

  SP = 1.D0 + A3*(LP/LS - 1.D0/(LS*LP)**3)    ! sigma_phi

  G(1) = LS*CPS
  G(2) = LS*SPS
  Q = 2.D0*P - SP*SPS/R
  G(3) = LS*Q/SS
  W = CPS*(SP - SS)/R
  G(4) = LS*W
  G(5) = 1.D0
  IF (.NOT. NEEDJ) RETURN

  ! derivatives of lp
  DLP(:) = 0.D0
  DLP(1) = 1.D0/R0
  DLP(5) = -R*C0/R0**2
  ! partial derivatives of sigma_s(ls, lp; alpha) and sigma_phi
  SLS = A3*(1.D0/LP + 3.D0/(LS**4*LP**3))
  SLP = A3*(-LS/LP**2 + 3.D0/(LS**3*LP**4))
  SA = (LS/LP - 1.D0/(LS*LP)**3)/3.D0
  PLS = A3*(-LP/LS**2 + 3.D0/(LS**4*LP**3))
  PLP = A3*(1.D0/LS + 3.D0/(LS**3*LP**4))
  PA = (LP/LS - 1.D0/(LS*LP)**3)/3.D0
  ! implicit function theorem: sigma_s(ls, lp, alpha) = U(4)
  DLS = (-SLP/SLS)*DLP
  DLS(4) = DLS(4) + 1.D0/SLS
  DLS(7) = DLS(7) - SA/SLS
  DSP = PLS*DLS + PLP*DLP
  DSP(7) = DSP(7) + PA

  DG(1,:) = CPS*DLS
  DG(1,3) = DG(1,3) - LS*SPS
  DG(2,:) = SPS*DLS
  DG(2,3) = DG(2,3) + LS*CPS

  DQ = -(SPS/R)*DSP
  DQ(1) = DQ(1) + SP*SPS/R**2
  DQ(3) = DQ(3) - SP*CPS/R
  DQ(6) = DQ(6) + 2.D0
  DG(3,:) = (Q/SS)*DLS + (LS/SS)*DQ
  DG(3,4) = DG(3,4) - LS*Q/SS**2

  DW = (CPS/R)*DSP
  DW(4) = DW(4) - CPS/R
  DW(1) = DW(1) - CPS*(SP - SS)/R**2
  DW(3) = DW(3) - SPS*(SP - SS)/R
  DG(4,:) = W*DLS + LS*DW
END SUBROUTINE DRL_LOCAL

!----------------------------------------------------------------------
SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), IJAC
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(OUT) :: F(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM,NDIM), DFDP(NDIM,*)
  DOUBLE PRECISION L0, DL0, A0, DA0, V0, DV0, LS, DLS(7), G(5), DG(5,7)

  DOUBLE PRECISION, PARAMETER :: PI = 3.14159265358979323846264338327950288D0
  DOUBLE PRECISION R, SPS, CPS, GA, GV, DGA(7), DGV(7)

  CALL DRL_GEOM(PAR(4), L0, DL0, A0, DA0, V0, DV0)
  CALL DRL_LOCAL(U, PAR(2), PAR(3), IJAC /= 0, LS, DLS, G, DG)
  F(1:5) = L0*G
  R = 0.D0; SPS = 0.D0; CPS = 0.D0; GA = 0.D0; GV = 0.D0
  IF (NDIM >= 7) THEN
     ! area and volume densities per unit s0, and their derivatives
     R = U(1)
     SPS = SIN(U(3))
     CPS = COS(U(3))
     GA = 2.D0*PI*R*LS
     GV = PI*R**2*LS*SPS
     F(6) = L0*GA
     F(7) = L0*GV
  END IF

  IF (IJAC == 0) RETURN
  IF (NDIM > 5) DFDU(:,:) = 0.D0
  DFDU(1:5,1:5) = L0*DG(:,1:5)
  IF (NDIM >= 7) THEN
     DGA = 2.D0*PI*R*DLS
     DGA(1) = DGA(1) + 2.D0*PI*LS
     DGV = PI*R**2*SPS*DLS
     DGV(1) = DGV(1) + 2.D0*PI*R*LS*SPS
     DGV(3) = DGV(3) + PI*R**2*LS*CPS
     DFDU(6,1:5) = L0*DGA(1:5)
     DFDU(7,1:5) = L0*DGV(1:5)
  END IF
  IF (IJAC == 1) RETURN
  DFDP(1:NDIM,1:7) = 0.D0
  DFDP(1:5,2) = L0*DG(:,6)
  DFDP(1:5,3) = L0*DG(:,7)
  DFDP(1:5,4) = DL0*G
  IF (NDIM >= 7) THEN
     DFDP(6,2) = L0*DGA(6)
     DFDP(6,3) = L0*DGA(7)
     DFDP(6,4) = DL0*GA
     DFDP(7,2) = L0*DGV(6)
     DFDP(7,3) = L0*DGV(7)
     DFDP(7,4) = DL0*GV
  END IF
END SUBROUTINE FUNC

!----------------------------------------------------------------------
SUBROUTINE STPNT(NDIM,U,PAR,T)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(INOUT) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(IN) :: T
  DOUBLE PRECISION, SAVE :: ALPHA = 1.D0, RHO = 0.5D0
  LOGICAL, SAVE :: FIRST = .TRUE.
  DOUBLE PRECISION, PARAMETER :: PI = 3.14159265358979323846264338327950288D0
  DOUBLE PRECISION L0, DL0, A0, DA0, V0, DV0, S0
  INTEGER IOS

  IF (FIRST) THEN
     OPEN(UNIT=47, FILE='droploon.par', STATUS='OLD', ACTION='READ', IOSTAT=IOS)
     IF (IOS == 0) THEN
        READ(47, *, IOSTAT=IOS) ALPHA, RHO
        IF (IOS /= 0) STOP 'droploon.f90: cannot read "alpha rho" from droploon.par'
        CLOSE(47)
     END IF
     FIRST = .FALSE.
  END IF

  CALL DRL_GEOM(RHO, L0, DL0, A0, DA0, V0, DV0)
  PAR(1) = 1.D0        ! lambda_A
  PAR(2) = 1.D0        ! P
  PAR(3) = ALPHA
  PAR(4) = RHO
  PAR(5) = 1.D0        ! V/V0
  PAR(6) = 1.D0        ! sigma_s at the apex
  PAR(7) = 1.D0        ! min sigma_s

  S0 = L0*T
  U(1) = SIN(S0)
  U(2) = 1.D0 - COS(S0)
  U(3) = S0
  U(4) = 1.D0
  U(5) = S0
  IF (NDIM >= 7) THEN
     U(6) = 2.D0*PI*(1.D0 - COS(S0))
     U(7) = PI*(2.D0/3.D0 - COS(S0) + COS(S0)**3/3.D0)
  END IF
END SUBROUTINE STPNT

!----------------------------------------------------------------------
SUBROUTINE BCND(NDIM,PAR,ICP,NBC,U0,U1,FB,IJAC,DBC)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), NBC, IJAC
  DOUBLE PRECISION, INTENT(IN) :: PAR(*), U0(NDIM), U1(NDIM)
  DOUBLE PRECISION, INTENT(OUT) :: FB(NBC)
  DOUBLE PRECISION, INTENT(INOUT) :: DBC(NBC,*)
  DOUBLE PRECISION L0, DL0, A0, DA0, V0, DV0

  FB(1) = U0(1)
  FB(2) = U0(2)
  FB(3) = U0(3)
  FB(4) = U0(5)
  FB(5) = U1(1) - PAR(4)
  IF (NDIM >= 7) THEN
     CALL DRL_GEOM(PAR(4), L0, DL0, A0, DA0, V0, DV0)
     FB(6) = U0(6)
     FB(7) = U0(7)
     FB(8) = U1(6) - A0*PAR(1)
     FB(9) = U1(7) - V0*PAR(5)
  END IF

  IF (IJAC == 0) RETURN
  DBC(1:NBC,1:2*NDIM) = 0.D0
  DBC(1,1) = 1.D0
  DBC(2,2) = 1.D0
  DBC(3,3) = 1.D0
  DBC(4,5) = 1.D0
  DBC(5,NDIM+1) = 1.D0
  IF (NDIM >= 7) THEN
     DBC(6,6) = 1.D0
     DBC(7,7) = 1.D0
     DBC(8,NDIM+6) = 1.D0
     DBC(9,NDIM+7) = 1.D0
  END IF
  IF (IJAC == 1) RETURN
  DBC(1:NBC,2*NDIM+1:2*NDIM+7) = 0.D0
  DBC(5,2*NDIM+4) = -1.D0
  IF (NDIM >= 7) THEN
     DBC(8,2*NDIM+1) = -A0
     DBC(8,2*NDIM+4) = -DA0*PAR(1)
     DBC(9,2*NDIM+4) = -DV0*PAR(5)
     DBC(9,2*NDIM+5) = -V0
  END IF
END SUBROUTINE BCND

!----------------------------------------------------------------------
SUBROUTINE ICND(NDIM,PAR,ICP,NINT,U,UOLD,UDOT,UPOLD,FI,IJAC,DINT)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), NINT, IJAC
  DOUBLE PRECISION, INTENT(IN) :: PAR(*)
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), UOLD(NDIM), UDOT(NDIM), UPOLD(NDIM)
  DOUBLE PRECISION, INTENT(OUT) :: FI(NINT)
  DOUBLE PRECISION, INTENT(INOUT) :: DINT(NINT,*)
  DOUBLE PRECISION, PARAMETER :: PI = 3.14159265358979323846264338327950288D0
  DOUBLE PRECISION L0, DL0, A0, DA0, V0, DV0, LS, DLS(7), G(5), DG(5,7)
  DOUBLE PRECISION R, SPS, CPS

  IF (NINT < 2) RETURN      ! NDIM = 7: area and volume are ODE states
  CALL DRL_GEOM(PAR(4), L0, DL0, A0, DA0, V0, DV0)
  CALL DRL_LOCAL(U, PAR(2), PAR(3), IJAC /= 0, LS, DLS, G, DG)
  R = U(1)
  SPS = SIN(U(3))
  CPS = COS(U(3))
  FI(1) = L0*2.D0*PI*R*LS - A0*PAR(1)
  FI(2) = L0*PI*R**2*LS*SPS - V0*PAR(5)

  IF (IJAC == 0) RETURN
  DINT(1:2,1:NDIM) = 0.D0
  DINT(1,1:5) = L0*2.D0*PI*R*DLS(1:5)
  DINT(1,1) = DINT(1,1) + L0*2.D0*PI*LS
  DINT(2,1:5) = L0*PI*R**2*SPS*DLS(1:5)
  DINT(2,1) = DINT(2,1) + L0*2.D0*PI*R*LS*SPS
  DINT(2,3) = DINT(2,3) + L0*PI*R**2*LS*CPS
  IF (IJAC == 1) RETURN
  DINT(1:2,NDIM+1:NDIM+7) = 0.D0
  DINT(1,NDIM+1) = -A0
  DINT(1,NDIM+2) = L0*2.D0*PI*R*DLS(6)
  DINT(1,NDIM+3) = L0*2.D0*PI*R*DLS(7)
  DINT(1,NDIM+4) = DL0*2.D0*PI*R*LS - DA0*PAR(1)
  DINT(2,NDIM+2) = L0*PI*R**2*SPS*DLS(6)
  DINT(2,NDIM+3) = L0*PI*R**2*SPS*DLS(7)
  DINT(2,NDIM+4) = DL0*PI*R**2*LS*SPS - DV0*PAR(5)
  DINT(2,NDIM+5) = -V0
END SUBROUTINE ICND

!----------------------------------------------------------------------
SUBROUTINE FOPT(NDIM,U,ICP,PAR,IJAC,FS,DFDU,DFDP)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), IJAC
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(OUT) :: FS
  DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM), DFDP(*)
  FS = 0.D0
END SUBROUTINE FOPT

!----------------------------------------------------------------------
SUBROUTINE PVLS(NDIM,U,PAR)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: PAR(*)
  DOUBLE PRECISION, EXTERNAL :: GETP
  LOGICAL, SAVE :: FIRST = .TRUE.
  INTEGER, PARAMETER :: LOGUNIT = 48
  ! U here is the whole discrete solution; GETP extracts from it
  PAR(6) = GETP('BV0', 4, U)
  PAR(7) = GETP('MIN', 4, U)
  ! fort.7/fort.8 carry 11 significant digits only: log every solution
  ! AUTO evaluates PVLS on at full precision (run_auto.py matches the UZ
  ! points of fort.7 against this log).
  IF (FIRST) THEN
     OPEN(UNIT=LOGUNIT, FILE='droploon_pvls.dat', STATUS='REPLACE', ACTION='WRITE')
     FIRST = .FALSE.
  END IF
  WRITE(LOGUNIT, '(5ES25.16E3)') PAR(1), PAR(2), PAR(5), PAR(6), PAR(7)
END SUBROUTINE PVLS
