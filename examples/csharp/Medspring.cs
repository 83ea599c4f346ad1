// medspring's C API (medspring.h) for C#, through P/Invoke, as a Unity plugin declares it:
// the library is libmedspring_c (medspring_c.dll on Windows), found on the library path.
using System;
using System.Runtime.InteropServices;

namespace Medspring
{
    public enum Status { Ok = 0, Input = 1, Simulation = 2, Argument = 3, Internal = 4 }

    public class MedspringException : Exception
    {
        public Status Status { get; }
        public MedspringException(Status status, string message) : base(message) { Status = status; }
    }

    internal static class Native
    {
        const string Lib = "medspring_c";
        [DllImport(Lib)] public static extern IntPtr medspring_last_error();
        [DllImport(Lib)] public static extern IntPtr medspring_version();
        [DllImport(Lib)] public static extern Status medspring_write_phantom(string folder, double[] seedLpsMm);
        [DllImport(Lib)] public static extern Status medspring_tissue_from_image(string imagePath, double[] seedLpsMm,
                                                                                int vertices, string preset, out IntPtr tissue);
        [DllImport(Lib)] public static extern void medspring_tissue_destroy(IntPtr tissue);
        [DllImport(Lib)] public static extern Status medspring_tissue_counts(IntPtr tissue, out int points,
                                                                            out int surfacePoints, out int triangles);
        [DllImport(Lib)] public static extern Status medspring_tissue_positions_f(IntPtr tissue, float[] xyz, UIntPtr count);
        [DllImport(Lib)] public static extern Status medspring_tissue_grasp(IntPtr tissue, double[] atMm, double radiusMm,
                                                                           out int tool);
        [DllImport(Lib)] public static extern Status medspring_tissue_move_tool(IntPtr tissue, int tool, double[] positionMm);
        [DllImport(Lib)] public static extern Status medspring_tissue_tool_force(IntPtr tissue, int tool, double[] forceN);
        [DllImport(Lib)] public static extern Status medspring_tissue_step(IntPtr tissue, int steps);
    }

    /// A simulated tissue: positions in mm (LPS), forces in N. Every failure is a MedspringException
    /// with the library's message.
    public sealed class Tissue : IDisposable
    {
        IntPtr handle;
        public int Points { get; }
        public int SurfacePoints { get; }

        Tissue(IntPtr h)
        {
            handle = h;
            Check(Native.medspring_tissue_counts(handle, out int p, out int s, out int _));
            Points = p;
            SurfacePoints = s;
        }

        internal static void Check(Status status)
        {
            if (status != Status.Ok)
                throw new MedspringException(status, Marshal.PtrToStringAnsi(Native.medspring_last_error()));
        }

        public static string Version => Marshal.PtrToStringAnsi(Native.medspring_version());

        /// Writes the kidney phantom into `folder`; returns a seed inside its kidney (LPS mm).
        public static double[] WritePhantom(string folder)
        {
            var seed = new double[3];
            Check(Native.medspring_write_phantom(folder, seed));
            return seed;
        }

        public static Tissue FromImage(string imagePath, double[] seedLpsMm, int vertices = 0)
        {
            Check(Native.medspring_tissue_from_image(imagePath, seedLpsMm, vertices, "realtime", out IntPtr h));
            return new Tissue(h);
        }

        public float[] Positions()
        {
            var xyz = new float[3 * Points];
            Check(Native.medspring_tissue_positions_f(handle, xyz, (UIntPtr)xyz.Length));
            return xyz;
        }

        public int Grasp(double[] atMm, double radiusMm)
        {
            Check(Native.medspring_tissue_grasp(handle, atMm, radiusMm, out int tool));
            return tool;
        }

        public void MoveTool(int tool, double[] positionMm) => Check(Native.medspring_tissue_move_tool(handle, tool, positionMm));

        public double[] ToolForce(int tool)
        {
            var f = new double[3];
            Check(Native.medspring_tissue_tool_force(handle, tool, f));
            return f;
        }

        public void Step(int steps = 1) => Check(Native.medspring_tissue_step(handle, steps));

        public void Dispose()
        {
            if (handle != IntPtr.Zero) Native.medspring_tissue_destroy(handle);
            handle = IntPtr.Zero;
        }
    }
}
