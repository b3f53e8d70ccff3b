# The plant this run acted on, as the plant reports it.
environment: "local twin"
dt: 0.05
U: 12
model:
  kind: full
  dt: 0.05
  M_cart: 0.5
  m_pole: 0.075
  g: 9.806
  omega: 4.881653071189049
  inv_tau: 20.75180095541654
  kU_over_tau: 1.059719258572224
  f_c: 1.166390864012042
  f_d: 0.09727843708918459
  k_nu: 0.07035332644615992
  U: 12
  dry_sharpness: 1000
