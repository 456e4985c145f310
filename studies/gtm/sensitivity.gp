# The GTM sensitivity study (studies/gtm/sensitivity.toml) from its OUT.sensitivity.csv: per output
# (max |e_p|, max |e_r|, TV(u)), the first-order and total Sobol index of each variable with its
# 95 % bootstrap interval. Call (scripts/results/gtm.sh):
#   gnuplot -e "dir='results/gtm/sensitivity'" studies/gtm/sensitivity.gp
if (!exists("dir")) dir = "results/gtm/sensitivity"
set datafile separator ","
set terminal pngcairo size 1500,480 font "Sans,10" noenhanced
set grid ytics
set key outside bottom center horizontal
vars = "law.dfmrac.gamma2 law.dfmrac.omega1 law.dfmrac.tau_s damage.time_s actuators.channels[3].delay_s"
labels = "gamma2 Omega1 tau t_damage delay_r"
N = words(vars)
set xrange [0.5:N + 0.5]
set yrange [-0.2:*]
set for [k = 1:N] xtics add (word(labels, k) k)
set output dir."/sensitivity.png"
set multiplot layout 1,3 title "GTM left wingtip, DF-MRAC + ALR: Sobol indices (512 base points, Saltelli design), 95 % bootstrap intervals"
do for [panel = 1:3] {
  q = panel == 1 ? "max_abs_e_4" : panel == 2 ? "max_abs_e_6" : "tv_u"
  set title (panel == 1 ? "max |e_p|" : panel == 2 ? "max |e_r|" : "TV(u)")
  f = dir."/sensitivity.sensitivity.csv"
  plot for [k = 1:N] f using ((strcol(1) eq q && strcol(2) eq word(vars, k)) ? k - 0.12 : NaN):"S1":"S1_lo95":"S1_hi95" \
         with yerrorbars pt 7 lc rgb "#1f77b4" title (k == 1 ? "first order S1" : ""), \
       for [k = 1:N] f using ((strcol(1) eq q && strcol(2) eq word(vars, k)) ? k + 0.12 : NaN):"ST":"ST_lo95":"ST_hi95" \
         with yerrorbars pt 5 lc rgb "#d62728" title (k == 1 ? "total ST" : "")
}
unset multiplot
