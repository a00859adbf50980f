// A headless driver for the Mario AI Framework's world update, used by bench/engine_vs_java.py.
//
// It builds a world the way the reference traces were made (shared/platformer/traces/README.md,
// "How the traces were made"): new MarioWorld(null), visuals off, initializeLevel(text, timer),
// Mario's mode set, one update with no button held (tick 0).  Then it plays a key script, one
// bitmask per tick (LEFT 1, RIGHT 2, DOWN 4, SPEED 8, JUMP 16: the framework's boolean[5] order),
// calling only MarioWorld.update, and stops after the tick on which the game ends.
//
// Commands, one a line on standard input; every answer is one line on standard output:
//   level ID MODE TIMER_MS LEVEL_FILE SCRIPT_FILE   load a level and its script (one int a line)
//   trace ID        "trace ID STATUS N XY..." Mario's x and y after ticks 0..N-1, as the hex bits
//                   of the framework's float32 values (exact), then the final status
//   time ID TICKS   play whole episodes until at least TICKS ticks have been played; times only
//                   the update loops (world construction and tick 0 excluded):
//                   "time ID TICKS_PLAYED CPU_NS WALL_NS" (CPU = this thread's CPU time)
//   quit
//
// This file is the project's own code; it only calls the framework's public classes.

import engine.core.MarioWorld;
import engine.helper.GameStatus;

import java.io.BufferedReader;
import java.io.InputStreamReader;
import java.io.PrintStream;
import java.lang.management.ManagementFactory;
import java.lang.management.ThreadMXBean;
import java.nio.charset.StandardCharsets;
import java.nio.file.Files;
import java.nio.file.Paths;
import java.util.ArrayList;
import java.util.HashMap;
import java.util.List;
import java.util.Map;

public final class EngineDriver {
    private static final class Job {
        String text;
        int mode;
        int timerMs;
        boolean[][] actions;
    }

    private static final Map<String, Job> JOBS = new HashMap<>();
    private static final ThreadMXBean THREADS = ManagementFactory.getThreadMXBean();

    private static MarioWorld newWorld(Job job) {
        MarioWorld world = new MarioWorld(null);
        world.visuals = false;
        world.initializeLevel(job.text, job.timerMs);
        world.mario.isLarge = job.mode > 0;
        world.mario.isFire = job.mode > 1;
        world.update(new boolean[5]);
        return world;
    }

    private static boolean[] keys(int mask) {
        boolean[] a = new boolean[5];
        for (int i = 0; i < 5; i++) {
            a[i] = (mask >> i & 1) != 0;
        }
        return a;
    }

    public static void main(String[] args) throws Exception {
        BufferedReader in = new BufferedReader(new InputStreamReader(System.in, StandardCharsets.UTF_8));
        PrintStream out = new PrintStream(System.out, false, "UTF-8");
        String line;
        while ((line = in.readLine()) != null) {
            String[] w = line.trim().split(" ");
            switch (w[0]) {
                case "level": {
                    Job job = new Job();
                    job.mode = Integer.parseInt(w[2]);
                    job.timerMs = Integer.parseInt(w[3]);
                    job.text = new String(Files.readAllBytes(Paths.get(w[4])), StandardCharsets.UTF_8);
                    List<String> masks = Files.readAllLines(Paths.get(w[5]), StandardCharsets.UTF_8);
                    ArrayList<boolean[]> actions = new ArrayList<>();
                    for (String m : masks) {
                        if (!m.isEmpty()) {
                            actions.add(keys(Integer.parseInt(m.trim())));
                        }
                    }
                    job.actions = actions.toArray(new boolean[0][]);
                    JOBS.put(w[1], job);
                    out.println("level " + w[1] + " " + job.actions.length);
                    break;
                }
                case "trace": {
                    Job job = JOBS.get(w[1]);
                    MarioWorld world = newWorld(job);
                    StringBuilder xy = new StringBuilder();
                    int n = 1;
                    xy.append(' ').append(Integer.toHexString(Float.floatToRawIntBits(world.mario.x)));
                    xy.append(' ').append(Integer.toHexString(Float.floatToRawIntBits(world.mario.y)));
                    for (boolean[] a : job.actions) {
                        if (world.gameStatus != GameStatus.RUNNING) {
                            break;
                        }
                        world.update(a);
                        n++;
                        xy.append(' ').append(Integer.toHexString(Float.floatToRawIntBits(world.mario.x)));
                        xy.append(' ').append(Integer.toHexString(Float.floatToRawIntBits(world.mario.y)));
                    }
                    out.println("trace " + w[1] + " " + world.gameStatus + " " + n + xy);
                    break;
                }
                case "time": {
                    Job job = JOBS.get(w[1]);
                    long want = Long.parseLong(w[2]);
                    long played = 0;
                    long cpu = 0;
                    long wall = 0;
                    boolean[][] actions = job.actions;
                    while (played < want) {
                        MarioWorld world = newWorld(job);
                        long c0 = THREADS.getCurrentThreadCpuTime();
                        long t0 = System.nanoTime();
                        int k = 0;
                        while (k < actions.length && world.gameStatus == GameStatus.RUNNING) {
                            world.update(actions[k]);
                            k++;
                        }
                        wall += System.nanoTime() - t0;
                        cpu += THREADS.getCurrentThreadCpuTime() - c0;
                        played += k;
                        if (k == 0) {
                            break;
                        }
                    }
                    out.println("time " + w[1] + " " + played + " " + cpu + " " + wall);
                    break;
                }
                case "quit":
                    out.flush();
                    return;
                default:
                    out.println("error unknown command " + w[0]);
            }
            out.flush();
        }
    }
}
