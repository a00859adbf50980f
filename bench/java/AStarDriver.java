// Plays levels with the framework's A* agent (agents.robinBaumgarten, 40 ms of wall clock per
// tick), headless, in fire mode: one line per level, "PATH STATUS COMPLETION TICKS SECONDS".
// Used by bench/planner.py --java; compiled against the framework's classes.
import engine.core.MarioGame;
import engine.core.MarioResult;

import java.nio.file.Files;
import java.nio.file.Paths;

public class AStarDriver {
    public static void main(String[] args) throws Exception {
        int seconds = Integer.parseInt(args[0]);  // the game clock: 30 ms per tick
        for (int i = 1; i < args.length; i++) {
            String level = new String(Files.readAllBytes(Paths.get(args[i])));
            long start = System.nanoTime();
            MarioResult r = new MarioGame().runGame(new agents.robinBaumgarten.Agent(), level,
                    seconds, 2, false);
            double wall = (System.nanoTime() - start) / 1e9;
            int ticks = (seconds * 1000 - r.getRemainingTime()) / 30;
            System.out.println(args[i] + " " + r.getGameStatus() + " " + r.getCompletionPercentage()
                    + " " + ticks + " " + wall);
            System.out.flush();
        }
    }
}
