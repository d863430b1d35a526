// Builds the viewer into dist/ (static files the Stance server serves at `/`). `npm run dev`
// serves it with hot reload and forwards /ws to a server on STANCE_URL (default
// http://127.0.0.1:8080).
import {defineConfig} from 'vite';

const server = process.env.STANCE_URL || 'http://127.0.0.1:8080';

export default defineConfig({
  base: './',
  build: {
    outDir: 'dist',
    emptyOutDir: true,
    target: 'es2020',
    chunkSizeWarningLimit: 1000,
    sourcemap: false,
  },
  server: {
    proxy: {
      '/ws': {target: server, ws: true},
    },
  },
});
