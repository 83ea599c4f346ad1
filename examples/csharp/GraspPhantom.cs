// The phantom's kidney grasped and pulled from C#, as a Unity plugin's script would drive it:
//   mcs -out:GraspPhantom.exe GraspPhantom.cs Medspring.cs
//   LD_LIBRARY_PATH=<prefix>/lib mono GraspPhantom.exe <folder>
using System;
using Medspring;

static class GraspPhantom
{
    static int Main(string[] args)
    {
        string folder = args.Length > 0 ? args[0] : "phantom";
        double[] seed = Tissue.WritePhantom(folder);
        using (var tissue = Tissue.FromImage(folder + "/ct.nii.gz", seed, 300))
        {
            Console.WriteLine("medspring {0}: {1} points", Tissue.Version, tissue.Points);
            float[] x = tissue.Positions();
            int front = 0;  // the most anterior surface point (LPS: anterior is -y)
            for (int i = 1; i < tissue.SurfacePoints; ++i)
                if (x[3 * i + 1] < x[3 * front + 1]) front = i;
            var at = new double[] { x[3 * front], x[3 * front + 1], x[3 * front + 2] };
            int jaws = tissue.Grasp(at, 4.0);
            tissue.MoveTool(jaws, new double[] { at[0], at[1] - 5.0, at[2] });
            tissue.Step(500);  // half a second at 1 kHz
            double[] f = tissue.ToolForce(jaws);
            Console.WriteLine("reaction force ({0:F4}, {1:F4}, {2:F4}) N", f[0], f[1], f[2]);
            try
            {
                tissue.ToolForce(99);
                return 1;
            }
            catch (MedspringException e)
            {
                Console.WriteLine("a wrong tool id is refused: {0}", e.Message);
            }
            return f[1] > 0 ? 0 : 1;  // the kidney pulls the forceps back (+y)
        }
    }
}
