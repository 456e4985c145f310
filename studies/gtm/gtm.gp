# Figures 15-23 of Yucelen & Calise (2011) from results/gtm/<run>/trajectory.csv: p, q, r against
# the commands and the reference model, and the six surface deflections. The damage time (2 s) is
# marked; a run that diverged ends its time axis where it stopped, with a note. Call:
#   gnuplot -e "dir='results/gtm'" studies/gtm/gtm.gp
if (!exists("dir")) dir = "results/gtm"
set datafile separator ","
set terminal pngcairo size 1000,1000 font "Sans,10" noenhanced
set grid
set key top right
set xlabel "t (s)"
r2d = 180/pi
runs = "nominal_nominal lw_nominal lw_dfmrac lw_alr lw_alr_printed_gains lw_mrac lw_rud10ms_nominal lw_rud10ms_dfmrac lw_rud10ms_alr vt_nominal vt_dfmrac vt_alr vt_alr_printed_gains vt_mrac vt_ail70ms_nominal vt_ail70ms_dfmrac vt_ail70ms_alr nominal_realloc_nominal vt_realloc_nominal vt_realloc_dfmrac vt_realloc_alr"
# The same runs in words (studies/gtm/gtm.toml: "scaled gains" are Gamma_Omega2 x (180/pi)^2).
array titles[21] = [ \
  "undamaged, nominal controller", \
  "left wingtip off, nominal controller", \
  "left wingtip off, DF-MRAC (scaled gains)", \
  "left wingtip off, DF-MRAC + ALR (scaled gains)", \
  "left wingtip off, DF-MRAC + ALR (printed gains)", \
  "left wingtip off, MRAC", \
  "left wingtip off, 10 ms rudder delay, nominal controller", \
  "left wingtip off, 10 ms rudder delay, DF-MRAC (scaled gains)", \
  "left wingtip off, 10 ms rudder delay, DF-MRAC + ALR (scaled gains)", \
  "vertical tail off, nominal controller", \
  "vertical tail off, DF-MRAC (scaled gains)", \
  "vertical tail off, DF-MRAC + ALR (scaled gains)", \
  "vertical tail off, DF-MRAC + ALR (printed gains)", \
  "vertical tail off, MRAC", \
  "vertical tail off, 70 ms aileron delay, nominal controller", \
  "vertical tail off, 70 ms aileron delay, DF-MRAC (scaled gains)", \
  "vertical tail off, 70 ms aileron delay, DF-MRAC + ALR (scaled gains)", \
  "undamaged, yaw by spoilers and aileron, nominal controller", \
  "vertical tail off, yaw by spoilers and aileron, nominal controller", \
  "vertical tail off, yaw by spoilers and aileron, DF-MRAC (scaled gains)", \
  "vertical tail off, yaw by spoilers and aileron, DF-MRAC + ALR (scaled gains)"]
# One colour per channel, and a dash for the right spoiler.
array channels[6] = ["elevator", "aileron", "rudder", "left spoiler", "right spoiler", "stabilizer"]
colours = "#1f77b4 #ff7f0e #2ca02c #d62728 #9467bd #8c564b"
damage_t = 2.0
do for [k = 1:words(runs)] {
  run = word(runs, k)
  f = dir."/".run."/trajectory.csv"
  stats f using "t" nooutput
  t_end = STATS_max
  diverged = t_end < 30.0 - 1e-6
  set xrange [0:(diverged ? t_end : 30.0)]
  set arrow 1 from damage_t, graph 0 to damage_t, graph 1 nohead dt 3 lw 1.5 lc rgb "#444444"
  set label 1 "damage" at damage_t, graph 0.93 offset 0.5, 0 tc rgb "#444444"
  if (diverged) {
    set label 2 sprintf("diverged at t = %.2f s", t_end) at graph 0.98, graph 0.08 right tc rgb "#d62728"
  } else {
    unset label 2
  }
  set output dir."/".run.".png"
  set multiplot layout 4,1 title "GTM T2: ".titles[k]." (".run.")"
  set ylabel "p (deg/s)"
  plot f using "t":(column("r_1")*r2d) with lines dt 2 lc "black" title "command", \
       f using "t":(column("xm_4")*r2d) with lines lc rgb "#2ca02c" title "reference model", \
       f using "t":(column("x_4")*r2d) with lines lw 1.5 lc rgb "#1f77b4" title "p"
  set ylabel "q (deg/s)"
  plot f using "t":(column("r_2")*r2d) with lines dt 2 lc "black" title "command", \
       f using "t":(column("xm_5")*r2d) with lines lc rgb "#2ca02c" title "reference model", \
       f using "t":(column("x_5")*r2d) with lines lw 1.5 lc rgb "#1f77b4" title "q"
  set ylabel "r (deg/s)"
  plot f using "t":(column("r_3")*r2d) with lines dt 2 lc "black" title "command", \
       f using "t":(column("xm_6")*r2d) with lines lc rgb "#2ca02c" title "reference model", \
       f using "t":(column("x_6")*r2d) with lines lw 1.5 lc rgb "#1f77b4" title "r"
  set ylabel "deflection (deg)"
  plot for [i in "1 2 3 4 6"] f using "t":(column("act_".i)) with lines lw 1.2 lc rgb word(colours, i + 0) \
         title channels[i + 0], \
       f using "t":"act_5" with lines lw 1.2 dt 2 lc rgb word(colours, 5) title channels[5]
  unset multiplot
  unset output
}
